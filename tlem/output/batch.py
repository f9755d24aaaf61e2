"""A batch's files: its folder, the report of its trials and the cohort tables (the running of a session on Dask is
:func:`tlem.pipeline.batch.run_batch`).

- **Report**: ``OUT/batch_report.csv`` (trial, subject, status done/skipped/failed, seconds, the run's
  plausibility warnings (their number, and the messages joined by `` | ``), the verdict, error, folder, input hash), printed
  as a table.
- **Cohort**: the trials' ``cycles.csv`` (:mod:`tlem.output.cycles`) concatenated, with mean ± SD plots
  per subject and for the session, in ``OUT/cohort/`` (:mod:`tlem.output.cohort`).
- **Resuming**: :func:`complete_result` says whether a trial's folder holds a complete result of the same inputs
  and settings (``summary.json``: ``batch.input_hash``).
"""

from __future__ import annotations

import json
import os
import socket
import time as clock
from pathlib import Path

import pandas as pd

import tlem
from tlem.io.files import write_text_atomic
from tlem.output.cohort import draw_here, write_cohort
from tlem.output.cycles import FILE as CYCLES_FILE
from tlem.output.folders import BATCH, MARKER, clear_forced, is_tlem_result
from tlem.output.plotting import DEFAULT_BATCH_PLOTS, PLOTS

REPORT = "batch_report.csv"
COHORT = "cohort"  # the cohort tables' folder in the batch folder
REPORT_COLUMNS = (
    "trial",
    "subject",
    "status",
    "seconds",
    "warnings",
    "warning_messages",
    "verdict",
    "error",
    "folder",
    "input_hash",
)


def complete_result(folder: Path, digest: str) -> bool:
    """Whether ``folder`` holds a complete tlem result of the inputs and settings fingerprinted by ``digest``."""
    if not (is_tlem_result(folder) and (folder / CYCLES_FILE).is_file()):
        return False
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and (summary.get("batch") or {}).get("input_hash") == digest


def one_line(text: str) -> str:
    return " ".join(str(text).split())


def with_warnings(row: dict, warnings, verdict: dict | None = None) -> dict:
    """``row`` with the run's warnings (summary.json's): their number and their messages, one line each; and its
    verdict (summary.json's ``verdict``, :func:`tlem.stages.plausibility.verdict`) in words."""
    warnings = [one_line(w) for w in (warnings or [])]
    row["warnings"] = len(warnings)
    row["warning_messages"] = " | ".join(warnings)
    row["verdict"] = (
        ""
        if not verdict
        else (
            "no sign that the loads are not physiological"
            if verdict["physiological"]
            else "NOT physiological: " + ", ".join(verdict["not_physiological"])
        )
    )
    return row


def read_summary(folder: Path) -> dict:
    """A complete result's summary.json (a skipped trial's), {} if it cannot be read."""
    try:
        summary = json.loads((folder / "summary.json").read_text())
        return summary if isinstance(summary, dict) else {}
    except (OSError, ValueError):
        return {}


def name_problem(name: str) -> str | None:
    """Why a trial's ``name`` cannot name its result folder in the batch folder (None: it can). It must be one
    plain folder name there: not empty, no path (no separator, not absolute), not hidden (``.``, ``..``, the
    marker, tlem's temporaries ``.NAME.xxxxxxxx`` start with a dot), no control character, and not one of the
    batch's own files."""
    if not name.strip():
        return "is empty"
    if os.path.isabs(name):
        return "is an absolute path"
    if "/" in name or "\\" in name:
        return "is a path (it holds a separator, / or \\)"
    if name.startswith("."):
        return "starts with '.' (., .. and hidden names are not result folders)"
    if any(ord(c) < 32 for c in name):
        return "holds a control character"
    if name.casefold() in (REPORT, COHORT):
        return f"is the batch's own {'report' if name.casefold() == REPORT else 'cohort folder'}"
    return None


def make_batch_folder(out: Path) -> None:
    """The batch folder made and marked as a tlem result (once the cluster is up: no empty folder on errors); a
    folder ``--force`` allowed replacing (:func:`tlem.output.folders.clear_forced`) is removed first."""
    clear_forced(out)
    out.mkdir(parents=True, exist_ok=True)
    if not (out / MARKER).is_file():
        info = {
            "tlem_version": tlem.__version__,
            "command": BATCH,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "created": clock.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        (out / MARKER).write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")


def warning_words(row: dict) -> str:
    n = int(row.get("warnings") or 0)
    return f"   {n} warning{'s' * (n != 1)} (batch_report.csv, the trial's summary.json)" if n else ""


def write_report(rows: list[dict], order: list[str], out: Path, draw=draw_here) -> pd.DataFrame:
    """``OUT/batch_report.csv`` of the trials' rows (in the session's ``order`` of trial names) and the cohort tables
    of the trials not failed (``OUT/cohort/``; ``draw``: what draws its plots, :func:`tlem.output.cohort.write_cohort`);
    the report returned."""
    position = {name: k for k, name in enumerate(order)}
    report = pd.DataFrame(sorted(rows, key=lambda r: position[r["trial"]]), columns=list(REPORT_COLUMNS))
    write_text_atomic(out / REPORT, report.to_csv(index=False, float_format="%.3f"))
    complete = report[report["status"] != "failed"]
    write_cohort(
        [(r.trial, r.subject, Path(r.folder) / CYCLES_FILE) for r in complete.itertuples()], out / COHORT, draw=draw
    )
    return report


def print_report(report: pd.DataFrame, out: Path, seconds: float, plots: str = DEFAULT_BATCH_PLOTS) -> None:
    """The report as a table, the counts, and what was written (``plots``: the trials' ``--plots``)."""
    counts = report["status"].value_counts()
    print(f"{'trial':24s} {'subject':16s} {'status':8s} {'time':>8s} {'warnings':>8s}  error")
    for r in report.itertuples():
        print(f"{r.trial:24s} {r.subject:16s} {r.status:8s} {r.seconds:7.1f}s {r.warnings:8d}  {r.error}")
        for message in filter(None, (r.warning_messages if isinstance(r.warning_messages, str) else "").split(" | ")):
            print(f"{'':26s}warning: {message}")
        if isinstance(r.verdict, str) and r.verdict:
            print(f"{'':26s}verdict: {r.verdict} (the trial's summary.json)")
    print(
        f"tlem batch: {len(report)} trials in {seconds:.1f} s: "
        + ", ".join(f"{counts.get(s, 0)} {s}" for s in ("done", "skipped", "failed"))
    )
    cohort = out / "cohort"
    figures = sorted(p.name for p in cohort.glob("*.png")) if cohort.is_dir() else []
    drawn = f"mean ± SD plots {', '.join(figures)}" if figures else "no plots: no complete gait cycle in it"
    print(f"wrote {out}/{REPORT} and {out}/cohort/ (cycles.csv; {drawn})")
    default = ", tlem batch's default: --plots summary or all draws them" if plots == DEFAULT_BATCH_PLOTS else ""
    print(f"each trial's figures: {PLOTS[plots]} (--plots {plots}{default})")
