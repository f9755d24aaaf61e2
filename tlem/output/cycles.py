"""Cycle-normalised curves of a gait run: one tidy long-format table (``cycles.csv``) for cohort work.

Every complete gait cycle of a side (foot strike to the next strike of the same foot) whose stance
is on the force plates (``Cycle.stance_on_plates``: only those have measured ground reactions for
their stance, so their moments, muscle forces and contact forces are whole) and which lies inside
the analysed frames is resampled to 0, 1, ..., 100 % of the cycle (101 points, linear interpolation
in time). The rows hold, per side:

=================  ============================================================  ==========
quantity           variable                                                      unit
=================  ============================================================  ==========
angle              each joint coordinate of that side (``hip_flexion``, ...)     deg
moment             its net internal joint moment                                 N·m
moment_per_kg      the same divided by body mass                                 N·m/kg
contact_force      hip, knee, ankle, patellofemoral: ``_x``/``_y``/``_z``        N
                   (distal segment frame) and the magnitude (no suffix)
contact_force_bw   the magnitude in % body weight                                %BW
muscle_force       each muscle part (``tags["part"]``): sum of its elements      N
activation         each muscle part: PCSA-weighted mean of its elements          0..1
=================  ============================================================  ==========

Columns: ``side`` (r/l), ``cycle`` (0, 1, ... in time order among that side's kept cycles),
``cycle_start_s``, ``cycle_end_s``, ``percent``, ``quantity``, ``variable``, ``unit``, ``value``.
The batch (:mod:`tlem.output.batch`) concatenates the tables of a session with the trial and subject.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from tlem.io.files import csv_text, write_chunks_atomic
from tlem.io.trial import cycles_inside
from tlem.model.defaults import CONTACT_JOINTS

if TYPE_CHECKING:
    from tlem.pipeline.results import GaitResults

PERCENT = np.linspace(0.0, 100.0, 101)
COLUMNS = ("side", "cycle", "cycle_start_s", "cycle_end_s", "percent", "quantity", "variable", "unit", "value")
FILE = "cycles.csv"
FLOAT_FORMAT = "%.6g"  # the written precision of every number in cycles.csv


def complete_cycles(results: GaitResults, side: str) -> list[dict]:
    """The side's cycles (summary["trial"]["cycles"]) with their stance on the plates and inside the frames."""
    time = results.coordinates.index.to_numpy()
    return cycles_inside(results.summary["trial"]["cycles"][side], time[0], time[-1])


def _side_signals(results: GaitResults, side: str) -> list[tuple[str, str, str, np.ndarray]]:
    """(quantity, variable, unit, values over the frames) of one side."""
    mass = float(results.summary["inputs"]["mass_kg"])
    out = []
    suffix = f"_{side}"
    for name in results.coordinates.columns:
        if name.endswith(suffix):
            out.append(("angle", name[: -len(suffix)], "deg", results.coordinates[name].to_numpy()))
    for name in results.moments.columns:
        if name.endswith(f"{suffix}_moment"):
            values = results.moments[name].to_numpy()
            variable = name[: -len(f"{suffix}_moment")]
            out.append(("moment", variable, "N·m", values))
            out.append(("moment_per_kg", variable, "N·m/kg", values / mass))
    contact = results.contact_forces
    for joint in CONTACT_JOINTS:
        cols = [f"{joint}{suffix}_{a}_N" for a in "xyz"]
        if not all(c in contact.columns for c in cols):
            continue
        xyz = contact[cols].to_numpy()
        for a, axis in enumerate("xyz"):
            out.append(("contact_force", f"{joint}_{axis}", "N", xyz[:, a]))
        out.append(("contact_force", joint, "N", np.linalg.norm(xyz, axis=1)))
        if f"{joint}{suffix}_bw" in contact.columns:
            out.append(("contact_force_bw", joint, "%BW", contact[f"{joint}{suffix}_bw"].to_numpy()))
    out += _part_signals(results, side)
    return out


def _part_signals(results: GaitResults, side: str) -> list[tuple[str, str, str, np.ndarray]]:
    """Muscle part forces (sum) and activations (PCSA-weighted mean, as the plots: ``gait_plots.group_activations``)
    of one side, the elements grouped by ``tags["part"]``."""
    model = results.model
    if model is None or getattr(model, "muscles", None) is None:
        return []
    mmodel = model.muscles.mmodel
    parts, sides = list(mmodel.tags["part"]), list(mmodel.tags["side"])
    if len(parts) != results.muscle_forces.shape[1]:
        return []
    from tlem.output.gait_plots import group_activations, group_forces  # the plots' (heavy): where used

    forces = group_forces(results.muscle_forces, parts, sides)
    activations = group_activations(results.activations, parts, sides, mmodel.parameters["pcsa"])
    out = []
    for part in sorted({p for p, s in zip(parts, sides, strict=False) if s == side}):
        out.append(("muscle_force", part, "N", forces[f"{part}_{side}"].to_numpy()))
        out.append(("activation", part, "1", activations[f"{part}_{side}"].to_numpy()))
    return out


def cycle_table(results: GaitResults) -> pd.DataFrame:
    """The run's cycle-normalised curves (see the module doc); empty (with the columns) without a complete cycle."""
    frames = list(_cycle_frames(results))
    if not frames:
        return pd.DataFrame({c: pd.Series(dtype=float if c in ("percent", "value") else object) for c in COLUMNS})
    return pd.concat(frames, ignore_index=True)[list(COLUMNS)]


def _cycle_frames(results: GaitResults):
    """The rows of :func:`cycle_table`, one cycle's table at a time (side r first, then l; cycles in time order)."""
    time = results.coordinates.index.to_numpy()
    for side in "rl":
        cycles = complete_cycles(results, side)
        if not cycles:
            continue
        signals = _side_signals(results, side)
        for k, c in enumerate(cycles):
            at = c["start_s"] + PERCENT / 100.0 * (c["end_s"] - c["start_s"])
            n_sig = len(signals)
            values = np.concatenate([np.interp(at, time, v) for _, _, _, v in signals])
            yield pd.DataFrame(
                {
                    "side": side,
                    "cycle": k,
                    "cycle_start_s": c["start_s"],
                    "cycle_end_s": c["end_s"],
                    "percent": np.tile(PERCENT, n_sig),
                    "quantity": np.repeat([s[0] for s in signals], PERCENT.size),
                    "variable": np.repeat([s[1] for s in signals], PERCENT.size),
                    "unit": np.repeat([s[2] for s in signals], PERCENT.size),
                    "value": values,
                }
            )[list(COLUMNS)]


def write_cycle_table(results: GaitResults, folder: Path) -> Path:
    """``cycles.csv`` in ``folder`` (written whole or not at all), a cycle at a time: ten minutes of walking have
    ~1,000 cycles of ~40,000 rows each, which as one table took ~90 kB of memory per frame of the trial."""
    path = Path(folder) / FILE

    def chunks():
        first = True
        for frame in _cycle_frames(results):
            yield csv_text(frame, FLOAT_FORMAT, header=first)
            first = False
        if first:  # no complete cycle: the header alone, as the empty table writes it
            yield csv_text(cycle_table(results), FLOAT_FORMAT)

    write_chunks_atomic(path, chunks())
    return path
