"""Sections of a gait run's ``summary.json`` (:func:`tlem.pipeline.gait.solve_muscles` assembles them in order):
the software, the subject's strength, the model, the trial and its cycles, the reserves, the capsule, the fit's
residuals, units and conventions. Plain data from the run's results; nothing computed anew."""

from __future__ import annotations

import dataclasses
import platform
from importlib import metadata

import numpy as np
import pinocchio as pin

from tlem.model.build import TlemModel
from tlem.model.tendon_calibration import calibration_report

UNITS = {"angles": "deg", "moments": "N·m", "forces": "N", "contact_force_bw": "% body weight"}
CONVENTIONS = {
    "joint_moments": "internal net moments, positive in the coordinate's positive direction",
    "contact_forces": "force of the proximal on the distal segment at the joint centre, in the "
    "distal segment's frame (hip: on the femur, femur frame); patellofemoral: "
    "femur on patella, patella frame",
    "physeal_moment": "r x F_hip, r from the hip centre to midway between hip centre and greater "
    "trochanter (femur frame), thesis ch. 6.2.6",
}
NO_LEAD_IN = {
    "frames": 0,
    "why": "no time range, no frames before it, or IDO bounds: the first frame starts from IDO bounds (ifdo_start)",
}


def software() -> dict:
    """The versions of Python and the packages a run depends on."""
    return {"python": platform.python_version(), "pinocchio": pin.__version__, "numpy": np.__version__, **_versions()}


def _versions() -> dict:
    """The installed versions of the packages a run depends on, from their metadata: importing meshcat for its
    version cost a run that opens no viewer 0.4 s (with IPython), and its module carries no ``__version__``."""
    out = {}
    for name in ("proxsuite", "scipy", "ezc3d", "meshcat"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return out


def strength_section(settings, model: TlemModel, strength: dict | None) -> dict:
    """The subject's strength: the setting, sigma (N/cm²) and where the PCSA came from (``strength``: the report
    of :func:`tlem.model.strength.strength_report`, None for the specimen's)."""
    return {
        "setting": settings.strength,
        "sigma_n_cm2": settings.sigma_n_cm2,
        **(
            {"source": "TLEM 2.0 specimen PCSA x (subject mass / specimen mass) / length ratio"}
            if strength is None
            else {
                "source": "Handsfield et al. 2014 volumes / optimal fibre length",
                "mass_kg": model.mass,
                "height_m": model.height,
                **strength,
            }
        ),
    }


def model_section(model: TlemModel, elements: int) -> dict:
    """The model's settings, its markers (when placed), the number of elements and the tendon calibration."""
    placement = {} if model.marker_placement is None else {"marker_placement": model.marker_placement.to_dict()}
    return (
        model.settings
        | placement
        | {"elements": elements, "tendon_calibration": calibration_report(model, model.muscles.mmodel)[1]}
    )


def stance_reactions(cycle, time, predicted) -> str | None:
    """What carried a cycle's stance (strike to foot off): "measured" (the plates), "predicted", "measured and
    predicted"; None where nothing carried all of it (``stance_on_plates`` False). ``predicted`` (n,) bool: the
    frames of that side the run predicted (summary ``ground_reactions.predicted_frames``), None: none."""
    if not cycle.stance_on_plates:
        return None
    inside = (time >= cycle.start) & (time <= (cycle.foot_off if cycle.foot_off is not None else cycle.end))
    flags = np.zeros(time.size, bool) if predicted is None else np.asarray(predicted, bool)
    if not flags[inside].any():
        return "measured"
    return "predicted" if flags[inside].all() else "measured and predicted"


def trial_section(trial, time: np.ndarray, dt: float, cycles: dict, predicted: dict | None = None) -> dict:
    """The frames analysed (s), the lab-to-model rotation, the preparation and each side's cycles (s), with what
    carried each one's stance (:func:`stance_reactions`; ``predicted``: per side the frames predicted)."""
    predicted = predicted or {}
    return {
        "frames": int(time.size),
        "start_s": float(time[0]),
        "end_s": float(time[-1]),
        "dt_s": dt,
        "rotation_lab_to_model": np.asarray(trial.metadata.get("rotation_lab_to_model", np.eye(3))).tolist(),
        "prepare": trial.metadata.get("prepare"),
        "cycles": {
            s: [
                {
                    "start_s": c.start,
                    "end_s": c.end,
                    "foot_off_s": c.foot_off,
                    "source": c.source,
                    # the name is older than predicted reactions: True where any reaction carried the stance
                    "stance_on_plates": c.stance_on_plates,
                    "stance_reactions": stance_reactions(c, time, predicted.get(s)),
                }
                for c in cycles[s]
            ]
            for s in "rl"
        },
    }


def reserves_section(events: list, at_edges: dict) -> dict:
    """The reserve events, the frames with any, and those at the recording's edges (``at_edges``)."""
    return {"events": events, "frames_with_reserve_over_1Nm": int(len({e["frame"] for e in events})), **at_edges}


def ligaments_section(ligaments, balanced_names, balanced) -> dict | None:
    """The capsule lines' peak forces (N) and peak |moment| about each balanced coordinate (N·m); None without."""
    if ligaments is None:
        return None
    return {
        "max_force_N": dict(zip(ligaments.names, ligaments.forces.max(axis=0).tolist(), strict=False)),
        "max_abs_moment_Nm": {
            c: float(np.abs(ligaments.tau[:, j]).max()) for c, j in zip(balanced_names, balanced, strict=False)
        },
    }


def pelvis_residuals(idr) -> dict:
    """The largest |pelvis residual| force (N) and moment (N·m) per axis."""
    return {
        "force_N": np.abs(idr.residual_force).max(axis=0).tolist(),
        "moment_Nm": np.abs(idr.residual_moment).max(axis=0).tolist(),
    }


def ik_rms(values) -> dict | None:
    """Mean and largest RMS marker residual (m) of the inverse kinematics; None without (given coordinates)."""
    return None if values is None else {"mean": float(np.nanmean(values)), "max": float(np.nanmax(values))}


def findings_section(findings) -> list[dict]:
    """The plausibility findings as plain data."""
    return [dataclasses.asdict(f) | {"path": None if f.path is None else str(f.path)} for f in findings]
