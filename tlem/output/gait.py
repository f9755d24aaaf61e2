"""Writing a gait run's folder: OpenSim tables, ``summary.json``, plots, the viewer file, the scaled model.

The folder is built under a temporary name and moved into place when complete
(:func:`tlem.output.folders.atomic_folder`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tlem.io.opensim import write_table
from tlem.output.calibration import save_scaled
from tlem.output.cycles import write_cycle_table
from tlem.output.emg import write_emg
from tlem.output.folders import atomic_folder
from tlem.output.gait_plots import (  # the constant: scripts/validate_load_sharing.py
    BERGMANN_2001_PEAK_BW,
    angles_moments,
    contact_forces,
    write_plots,
)
from tlem.output.ground_reactions import write_ground_reactions
from tlem.output.jsonfile import write_json
from tlem.output.osim import table_model_header
from tlem.output.plotting import DEFAULT_PLOTS, PLOTS, drawn_aside
from tlem.output.viewer_file import ViewerResults, save_results
from tlem.pipeline.results import GaitResults
from tlem.stages.body_mass import G

__all__ = ["BERGMANN_2001_PEAK_BW", "DEFAULT_PLOTS", "PLOTS", "write_results"]


def write_results(results: GaitResults, out: Path, plots: str = DEFAULT_PLOTS) -> Path:
    """Write the run's folder atomically (a temporary folder renamed into place when complete); ``plots``: which
    figures (:data:`PLOTS`)."""
    if plots not in PLOTS:
        raise ValueError(f"plots must be one of {', '.join(PLOTS)}, not {plots!r}")
    out = Path(out)
    with atomic_folder(out) as tmp:
        # the tables, the viewer file and the model in a second process while this one draws the plots (a tenth to
        # a sixth of the writing's CPU: docs/performance.md); the same files where that cannot be, written here after
        with drawn_aside(lambda: _write_tables(results, tmp), draws=False):
            _draw(results, tmp, plots)
        # emg.sto, and emg.png with every plot, when EMG channels map to muscles (tlem.output.emg)
        write_emg(results, tmp, draw=plots == "all")
        drawn = {"choice": plots, "means": PLOTS[plots], "files": sorted(p.name for p in tmp.glob("*.png"))}
        # with the run's muscle_ranking (tlem.pipeline.cycle_views), drawn or not
        write_json(tmp / "summary.json", {**results.summary, "plots": drawn})
    return out


def _draw(results: GaitResults, folder: Path, plots: str) -> None:
    """The plots chosen (:data:`PLOTS`) into ``folder``."""
    if plots == "all":
        write_plots(results, folder)  # tlem.output.gait_plots
    elif plots == "summary":
        with drawn_aside(lambda: angles_moments(results, folder / "angles_moments.png")):
            contact_forces(results, folder / "contact_forces.png")


def _write_tables(results: GaitResults, tmp: Path) -> None:
    """The OpenSim tables, ``cycles.csv``, ``viewer.npz`` and the scaled model into the folder ``tmp``."""
    s = results.summary
    common = {
        "tlem_version": s["tlem_version"],
        "trial": s["inputs"]["trial"],
        **(
            table_model_header(results.model, "model/" if results.scaled is not None else None)
            if results.model is not None
            else {}
        ),
    }  # which model, mass, height, how to get its .osim
    time = results.coordinates.index.to_numpy()
    write_table(
        tmp / "coordinates.mot",
        time,
        results.coordinates,
        {
            **common,
            "units": "degrees for angles, m for pelvis_t*",
            "signs": "flexion, adduction, internal rotation, knee flexion, dorsiflexion, inversion, lumbar extension positive",
        },
        in_degrees=True,
    )
    write_table(
        tmp / "moments.sto",
        time,
        results.moments,
        {
            **common,
            "units": "N m (joint moments), N (pelvis residual forces); world frame for pelvis residuals",
            "signs": "internal net joint moments, positive in the coordinate's positive direction",
        },
    )
    write_table(
        tmp / "muscle_forces.sto",
        time,
        results.muscle_forces,
        {
            **common,
            "units": "N (element tension)",
            "criterion": s["settings"]["criterion"],
            "bounds": s["settings"]["bounds"],
        },
    )
    if results.ligament_forces is not None:  # settings.hip_ligaments
        write_table(
            tmp / "ligament_forces.sto",
            time,
            results.ligament_forces,
            {
                **common,
                "units": "N (line tension)",
                "force_law": "hip capsule lines of TLEM 2.0 Table A4, Blankevoort & Huiskes 1991 force-strain law",
            },
        )
    write_table(tmp / "activations.sto", time, results.activations, {**common, "units": "activation 0..1"})
    if results.neural_input is not None:
        write_table(
            tmp / "neural_input.sto", time, results.neural_input, {**common, "units": "neural input 0..1 (IFDO)"}
        )
    write_table(
        tmp / "contact_forces.sto",
        time,
        results.contact_forces,
        {
            **common,
            "units": "N and % body weight (_bw); physeal moment N m",
            "frames": "force of the proximal on the distal segment, in the distal segment frame (hip: femur, knee: "
            "tibia, ankle: talus); patellofemoral: femur on patella in the patella frame",
            "signs": "x anterior, y superior, z right (left side: z right as well, mirrored segment frames)",
            "infeasible": "infeasible_<side>: 1 where no muscle forces within the load sharing's bounds balance the "
            "leg's moments (min_reserve_<side>_Nm, the smallest total reserve, above "
            f"{s['settings'].get('reserve_report_nm', 1.0)} N m; tlem.stages.feasibility)",
        },
    )
    write_table(tmp / "reserves.sto", time, results.reserves, {**common, "units": "N m"})
    predicted = s.get("ground_reactions", {}).get("predicted_frames")  # issue 32: which feet and frames
    write_ground_reactions(tmp, time, results.ground_reactions, predicted, common)
    write_cycle_table(results, tmp)  # cycles.csv: cycle-normalised curves (tlem.output.cycles)
    _viewer_file(results, tmp)
    if results.scaled is not None:
        save_scaled(results.scaled, tmp / "model")


def _viewer_file(results: GaitResults, folder: Path) -> None:
    """``viewer.npz`` for ``tlem view RESULTS_DIR`` (:class:`tlem.output.viewer_file.ViewerResults`)."""
    grf = {}
    predicted = results.summary.get("ground_reactions", {}).get("predicted_frames") or {}
    for gr in results.ground_reactions:
        cop = np.where(np.isfinite(gr.cop), gr.cop, 0.0)
        grf[gr.side] = {"force": gr.force, "cop": cop}
        if gr.side in predicted:
            grf[gr.side]["predicted"] = np.asarray(predicted[gr.side], bool)
    contact = {}
    for joint in ("hip", "knee"):
        for s in "rl":
            cols = [f"{joint}_{s}_{a}_N" for a in "xyz"]
            contact[f"{joint}_{s}"] = results.contact_forces[cols].to_numpy()
    save_results(
        folder,
        ViewerResults(
            time=results.coordinates.index.to_numpy(),
            q=results.q,
            element_names=tuple(results.muscle_forces.columns),
            activations=np.clip(results.activations.to_numpy(), 0.0, 1.0),
            ground_reactions=grf,
            contact_forces=contact,
            body_weight=results.summary["inputs"]["mass_kg"] * G,
        ),
    )
