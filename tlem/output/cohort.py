"""A session's cohort tables and plots: the trials' ``cycles.csv`` side by side.

``cohort/cycles.csv`` is every trial's :mod:`tlem.output.cycles` table with ``trial`` and ``subject``
columns in front; ``cohort/subject_<subject>.png`` and ``cohort/session.png`` plot mean ± SD over the cycles
(all cycles of all trials of the subject, or of the session; per side) of the joint angles, the joint
moments per kg and the contact forces in %BW; ``cohort/inputs.json`` holds the digest of the trials' tables they
were made from, so that a rerun of the same trials keeps the folder as it is.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

import tlem
from tlem.io.files import csv_text, write_chunks_atomic, write_text_atomic
from tlem.model.defaults import CONTACT_JOINTS
from tlem.output import plotting
from tlem.output.cycles import COLUMNS, FLOAT_FORMAT
from tlem.output.folders import atomic_folder, is_tlem_result
from tlem.output.plotting import TITLE_Y, fixed_layout, pyplot, top_title

PANELS = (  # (quantity, unit label, variables): one row of the figure each
    ("angle", "angle (deg)", ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle")),
    ("moment_per_kg", "moment (N·m/kg)", ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle")),
    ("contact_force_bw", "contact force (%BW)", CONTACT_JOINTS),
)
SIDES = (("r", "C3", "right"), ("l", "C0", "left"))


def cohort_table(items) -> pd.DataFrame:
    """``items``: (trial, subject, cycles.csv path); the tables concatenated (missing files left out)."""
    frames = []
    for trial, subject, path in items:
        path = Path(path)
        if not path.is_file():
            continue
        table = pd.read_csv(path, dtype={"side": str, "quantity": str, "variable": str, "unit": str})
        if len(table):
            frames.append(table.assign(trial=trial, subject=subject))
    columns = ["trial", "subject", *COLUMNS]
    if not frames:
        return pd.DataFrame(columns=columns)
    return pd.concat(frames, ignore_index=True).reindex(columns=columns)  # a column an older file lacks: empty


def mean_sd(table: pd.DataFrame, quantity: str, variable: str, side: str):
    """(percent, mean, SD, number of cycles) of one curve over the table's cycles (SD 0 for one cycle)."""
    rows = table[(table["quantity"] == quantity) & (table["variable"] == variable) & (table["side"] == side)]
    return _mean_sd(rows)


def _mean_sd(rows: pd.DataFrame):
    if rows.empty:
        return None
    curves = rows.pivot_table(index=["trial", "cycle"], columns="percent", values="value")
    values = curves.to_numpy()
    sd = values.std(axis=0, ddof=1) if len(values) > 1 else np.zeros(values.shape[1])
    return curves.columns.to_numpy(dtype=float), values.mean(axis=0), sd, len(values)


def cohort_curves(table: pd.DataFrame) -> dict:
    """``{(quantity, variable, side): (percent, mean, SD, number of cycles)}`` of the curves :data:`PANELS` draws
    (the panels' rows found once: a session's table has ~40,000 rows a cycle, and a filter per curve took seconds)."""
    drawn = table[
        table["quantity"].isin([q for q, _, _ in PANELS])
        & table["variable"].isin([v for _, _, variables in PANELS for v in variables])
    ]
    return {key: _mean_sd(rows) for key, rows in drawn.groupby(["quantity", "variable", "side"], sort=False)}


def plot_cohort(table: pd.DataFrame, path: Path, title: str) -> None:
    """``path``: mean ± SD over the table's cycles of the :data:`PANELS` curves, per side."""
    plot_curves(cohort_curves(table), path, title)


def plot_curves(curves: dict, path: Path, title: str) -> None:
    """``path``: the figure of :func:`plot_cohort` from its :func:`cohort_curves` (small: a process that draws it
    needs no table)."""
    plt = pyplot()
    fig, axes = plt.subplots(len(PANELS), 4, figsize=(13, 8.5))
    for i, (quantity, label, variables) in enumerate(PANELS):
        for j, variable in enumerate(variables):
            ax = axes[i, j]
            for side, colour, name in SIDES:
                curve = curves.get((quantity, variable, side))
                if curve is None:
                    continue
                pct, mean, sd, n = curve
                ax.fill_between(pct, mean - sd, mean + sd, color=colour, alpha=0.2, lw=0)
                ax.plot(pct, mean, colour, lw=1.2, label=f"{name} (n={n})")
            ax.set_title(variable.replace("_", " "), fontsize=9, y=TITLE_Y)
            ax.tick_params(labelsize=7)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if i == len(PANELS) - 1:
                ax.set_xlabel("% gait cycle (own side)", fontsize=8)
            if ax.has_data():
                ax.legend(fontsize=6)
    top = top_title(fig, f"{title}: mean ± SD over cycles", fontsize=10)
    fixed_layout(fig, left=0.7, right=0.15, bottom=0.5, top=top + 0.3, wspace=0.55, hspace=0.55)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def draw_here(jobs) -> None:
    """Draw ``(curves, path, title)`` jobs (:func:`plot_curves`) one after the other in this process."""
    for job in jobs:
        plot_curves(*job)


def _file_name(subject: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", subject) or "subject"


#: in the cohort folder: the digest of its inputs and the files written from them (a rerun of the same trials keeps them)
INPUTS_FILE = "inputs.json"


def cohort_digest(items) -> str:
    """SHA-256 of tlem's version, of the code that writes and draws the cohort (this module's and the plotting
    module's source: a change of them within a version writes the cohort again), and of each item's trial, subject
    and ``cycles.csv`` bytes (a missing file too)."""
    digest = hashlib.sha256(tlem.__version__.encode())
    for module in (__file__, plotting.__file__):
        digest.update(Path(module).read_bytes())
    for trial, subject, path in items:
        digest.update(json.dumps([str(trial), str(subject)]).encode())
        try:
            digest.update(Path(path).read_bytes())
        except OSError:
            digest.update(b"<missing>")
    return digest.hexdigest()


def _kept(folder: Path, digest: str) -> bool:
    """Whether ``folder`` is a cohort written from the inputs of ``digest`` with all its files still there."""
    try:
        info = json.loads((folder / INPUTS_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return (
        isinstance(info, dict)
        and info.get("input_hash") == digest
        and is_tlem_result(folder)
        and all((folder / name).is_file() for name in info.get("files", []))
    )


def write_cohort(items, folder, draw=draw_here) -> Path:
    """``folder`` (atomically): the cohort table, a plot per subject and one for the session; kept as it is when it
    was written from the same inputs (:func:`cohort_digest`) and none of its files is gone. ``draw``: a callable
    given the plots' ``(curves, path, title)`` jobs that draws them all (:func:`draw_here`; a batch: its workers)."""
    folder = Path(folder)
    digest = cohort_digest(items)
    if _kept(folder, digest):
        return folder
    table = cohort_table(items)
    with atomic_folder(folder) as tmp:
        write_chunks_atomic(tmp / "cycles.csv", _table_text(items))
        if len(table):
            jobs = [
                (cohort_curves(rows), tmp / f"subject_{_file_name(str(subject))}.png", f"subject {subject}")
                for subject, rows in table.groupby("subject")
            ]
            jobs.append(
                (
                    cohort_curves(table),
                    tmp / "session.png",
                    f"session ({table['subject'].nunique()} subjects, {table['trial'].nunique()} trials)",
                )
            )
            draw(jobs)
        files = sorted(p.name for p in tmp.iterdir() if not p.name.startswith("."))
        write_text_atomic(tmp / INPUTS_FILE, json.dumps({"input_hash": digest, "files": files}, indent=1) + "\n")
    return folder


def _table_text(items):
    """The text of :func:`cohort_table` (as ``csv_text`` writes it): each trial's ``cycles.csv`` line by line behind
    its trial and subject, the values as the trial wrote them (``FLOAT_FORMAT``: parsing and formatting them again was
    a quarter of a batch's cohort step). Only a file as :func:`tlem.output.cycles.write_cycle_table` writes it is
    joined so (this version's header, LF line ends, one row a line, no quotes, a final line end); any other goes
    through the table (parsed and written again)."""
    columns = ["trial", "subject", *COLUMNS]
    yield csv_text(pd.DataFrame(columns=columns), FLOAT_FORMAT)
    for trial, subject, path in items:
        path = Path(path)
        if not path.is_file():
            continue
        text = path.read_text(encoding="utf-8")
        header, _, body = text.partition("\n")
        rows = body.split("\n")[:-1]  # the text after the last line end: empty in a file tlem wrote
        if header != ",".join(COLUMNS) or not text.endswith("\n") or "\r" in body or '"' in body or "" in rows:
            yield csv_text(cohort_table([(trial, subject, path)]), FLOAT_FORMAT, header=False)
            continue
        prefix = csv_text(pd.DataFrame({"trial": [trial], "subject": [subject]}), FLOAT_FORMAT, header=False)
        prefix = prefix.rstrip("\n") + ","
        yield "".join(f"{prefix}{row}\n" for row in rows)
