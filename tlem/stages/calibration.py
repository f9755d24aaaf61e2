"""Calibration to a subject: the TLEM model scaled and its markers placed from a static trial.

Thesis appendix, "Scaling 1-4" (DESIGN §4.3); the geometry (segment factors from landmark
distances, the scaled dataset and muscle parameters, the hip-centre regression) is
:mod:`tlem.model.scaling`. This stage measures the static trial:

1. the static frames, prepared to the model frame with the run's filter cutoffs
   (:func:`static_frames`): the frames in which every landmark marker of the set is present; of a
   standing trial all of them, of a moving one (no static trial given) the stretch of consecutive
   such frames in which the markers move least;
2. the segment factors (:func:`tlem.model.scaling.estimate_factors`) and the scaled model
   (:func:`tlem.model.build.build_model` on the scaled dataset);
3. inverse kinematics of the static pose with the landmark markers on the scaled landmarks;
4. the feet set flat on the floor in a standing trial (:func:`flat_feet`), then the markers
   registered on their segments in that pose (:func:`tlem.stages.inverse_kinematics.register`);
5. a last fit of every marker, for the report's residuals.

The result (:class:`ScaledModel`) is data; :mod:`tlem.output.calibration` writes it.
"""

from __future__ import annotations

import dataclasses
import warnings
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from tlem.errors import TlemError, about
from tlem.io.prepare import DEFAULT_CUTOFF_HZ, prepare
from tlem.model.build import TlemModel, build_model
from tlem.model.dataset import load_dataset
from tlem.model.markersets import MarkerPlacement, MarkerSet, landmark_point, load_markerset, match_markerset
from tlem.model.scaling import (
    MIRROR,
    SPECIMEN_MASS_KG,
    FactorEstimate,
    estimate_factors,
    plantar_normal,
    scale_dataset,
    tibial_torsion,
)
from tlem.model.tendon_calibration import calibration_report
from tlem.stages.inverse_kinematics import IKResult, InverseKinematics, register

GENERIC_STATURE_M = 1.74  # the thesis's specimen (ch. 2); only when neither a height nor leg markers are given


def flat_feet(model, q_frames: np.ndarray) -> np.ndarray:
    """Static poses (n, nq) with each foot flat on the floor, every other coordinate unchanged.

    In a standing trial the sole is on the floor. The foot markers of a shod subject sit on the shoe,
    centimetres above the plantar landmarks they are mapped to, and a marker fit then tilts the foot
    (subject01: the ankle at its 12.6° dorsiflexion limit). As the "foot flat" option of Vicon's
    Plug-in Gait does for its foot offsets, the foot's orientation in the static pose is taken from the
    floor instead: the ankle and subtalar angles are solved (Gauss-Newton, 2 equations in 2 unknowns)
    so that the plantar normal (:func:`plantar_normal`) is vertical (world y); the foot's heading
    then follows from the tibia. The foot markers are registered in this pose.
    """
    pm = model.pin_model
    data = pm.createData()
    normal = plantar_normal(model.dataset)
    out = np.array(q_frames, float)
    for side in ("r", "l"):
        fid = pm.getFrameId(f"foot_{side}")
        n_local = normal if side == "r" else MIRROR @ normal
        idx = [1 + model.coordinate_names.index(f"{c}_{side}") for c in ("ankle_angle", "subtalar_angle")]
        jids = [pm.getJointId(f"{c}_{side}") for c in ("ankle_angle", "subtalar_angle")]
        for q in out:
            for _ in range(50):
                pin.computeJointJacobians(pm, data, q)
                pin.updateFramePlacements(pm, data)
                n_world = data.oMf[fid].rotation @ n_local
                tilt = n_world[[0, 2]]
                if np.max(np.abs(tilt)) < 1e-12:
                    break
                # d n/dt = w x n, with w the joint axes' angular velocities in world axes
                axes = [
                    pin.getJointJacobian(pm, data, j, pin.ReferenceFrame.WORLD)[3:, pm.joints[j].idx_v] for j in jids
                ]
                jac = np.column_stack([np.cross(a, n_world)[[0, 2]] for a in axes])
                step = np.linalg.lstsq(jac, -tilt, rcond=None)[0]
                q[idx] += step * min(1.0, 0.3 / max(np.max(np.abs(step)), 1e-300))  # at most 0.3 rad a step
            else:
                raise TlemError(
                    f"the {side} foot could not be set flat in the static pose (ankle and subtalar "
                    f"angles did not converge)"
                )
    return out


@dataclass
class ScaledModel:
    """The result of :func:`scale_model`.

    model: the scaled :class:`tlem.model.build.TlemModel`, its ``marker_placement`` the model markers.
    placement: the model markers (landmark markers from the scaled dataset, cluster markers registered).
    estimate: the :class:`FactorEstimate`.
    static_landmarks: IK of the static frames with the landmark markers only (the scaling residuals; the
        plain marker fit, before the feet are set flat).
    static_all: IK of the static frames with every marker after registration.
    report: plain-data report (also written as report.json / report.md).
    tendon_calibration: per element, its tendon calibration
        (:func:`tlem.model.tendon_calibration.calibration_report`'s rows: ``tendon_calibration.csv``).
    """

    model: TlemModel
    placement: MarkerPlacement
    estimate: FactorEstimate
    static_landmarks: IKResult
    static_all: IKResult
    report: dict
    tendon_calibration: list[dict] = dataclasses.field(default_factory=list)


def _is_moving(trial, names, threshold: float = 0.10) -> float:
    """Largest horizontal excursion (m) of the centroid of the given markers over the trial."""
    pos = trial.markers.positions[:, [trial.markers.names.index(n) for n in names], :]
    with warnings.catch_warnings():  # frames without any of the markers (NaN) are dropped below
        warnings.simplefilter("ignore", RuntimeWarning)
        c = np.nanmean(pos, axis=1)
    c = c[np.all(np.isfinite(c), axis=1)]
    if len(c) < 2:
        return 0.0
    horizontal = c[:, [0, 2]]
    return float(np.max(np.linalg.norm(horizontal - horizontal[0], axis=1)))


def _names(names) -> str:
    names = list(names)
    return ", ".join(names[:10]) + (f" and {len(names) - 10} more" if len(names) > 10 else "")


def static_frames(
    positions: np.ndarray, time: np.ndarray, names, landmark_names, *, moving: bool, window: int = 10
) -> tuple[np.ndarray, str, list[str]]:
    """The static frames of a trial: indices, how they were chosen (for the report), notes.

    ``positions`` (n, m, 3) m of the markers ``names``; ``landmark_names`` the landmark markers of
    the set that the trial has (in some frame). Only frames in which every one of them is present
    are used: a frame without a knee or heel marker would take that measurement from fewer frames
    or none. A marker present in fewer than half of the frames is not required (a marker seen in
    a few frames would otherwise decide the static frames), nor, if still no frame has them all,
    the marker missing in most frames, until some frames qualify; both are named in a note.

    A standing trial (``moving`` False): every such frame. A moving trial: the ``window``
    consecutive such frames (fewer if there is no longer run) over which the landmark markers
    travel the shortest path, summed over the markers — the subject stands, or moves, least there.
    Ties go to the earliest window, so a walk that starts from standing uses its first frames.
    """
    idx = {n: names.index(n) for n in landmark_names}
    present = {n: np.all(np.isfinite(positions[:, i, :]), axis=1) for n, i in idx.items()}
    notes: list[str] = []
    dropped = [n for n in landmark_names if present[n].sum() < 0.5 * len(time)]
    required = [n for n in landmark_names if n not in dropped]
    complete = np.ones(len(time), bool)
    while required:
        complete = np.all([present[n] for n in required], axis=0)
        if complete.any():
            break
        worst = min(required, key=lambda n: present[n].sum())
        required.remove(worst)
        dropped.append(worst)
    if dropped:
        notes.append(
            f"the static frames are chosen without requiring {_names(dropped)} (missing in half of the "
            f"frames or more, or in every frame where the other landmark markers are present)"
        )
    frames = np.flatnonzero(complete)
    if frames.size == 0:
        raise TlemError("no static frame has any landmark marker of the set")
    skipped = len(time) - frames.size
    if not moving:
        how = (
            "all frames (static trial)"
            if skipped == 0
            else f"the {frames.size} of {len(time)} frames with every landmark marker present (static trial)"
        )
        return frames, how, notes
    # runs of consecutive complete frames
    breaks = np.flatnonzero(np.diff(frames) != 1) + 1
    runs = [r for r in np.split(frames, breaks) if r.size]
    width = min(window, max(r.size for r in runs))
    pos = positions[:, [idx[n] for n in required], :]
    step = np.zeros(len(time))
    step[1:] = np.sum(np.linalg.norm(np.diff(pos, axis=0), axis=2), axis=1)  # NaN where a frame is incomplete
    best, best_path = None, np.inf
    for run in runs:
        for k in range(run.size - width + 1):
            sel = run[k : k + width]
            path = float(np.sum(step[sel[1:]]))
            if path < best_path - 1e-12:
                best, best_path = sel, path
    how = (
        f"{best.size} consecutive frames, {time[best[0]]:.3f}–{time[best[-1]]:.3f} s, with every landmark marker "
        f"present and the least marker travel ({1000 * best_path / max(len(required), 1):.0f} mm per marker)"
    )
    if best[0] == 0:
        how = f"the first {best.size} frames: {how}"
    return best, how, notes


def scale_model(
    trial,
    mass: float,
    height: float | None = None,
    markerset=None,
    *,
    time_range: tuple[float, float] | None = None,
    first_frames: int = 10,
    max_frames: int = 60,
    specimen_mass: float = SPECIMEN_MASS_KG,
    register_landmarks: bool = True,
    moving_threshold: float = 0.10,
    foot_flat: bool | None = None,
    cutoff: float | dict | None = DEFAULT_CUTOFF_HZ,
) -> ScaledModel:
    """Scale TLEM 2.0 to a subject from a static trial (see the module doc).

    Parameters
    ----------
    trial: a :class:`tlem.io.trial.Trial` (lab frame: it is prepared here; or model frame).
    mass: body mass, kg.
    height: stature, m (inertia regression); default: the trial's subject height, else the
        specimen's 1.74 m times the mean of the femur and tibia factors.
    markerset: a MarkerSet, a shipped name, a TOML path, or None to pick the best-matching shipped set.
    time_range: (start, end) s of the static frames (of those, the frames with every landmark marker
        present); default (:func:`static_frames`): the frames with every landmark marker present, all
        of them in a standing trial, or, when the pelvis markers move more than ``moving_threshold``
        m (a walking trial), the ``first_frames`` consecutive ones in which the markers move least.
    max_frames: at most this many static frames (evenly spaced) are used.
    specimen_mass: kg, the specimen's body mass for the muscle mass and PCSA ratios.
    register_landmarks: also register the landmark markers on their segments from the static
        trial (OpenSim-style marker placement); by default only cluster markers are registered and
        landmark markers stay on the scaled landmarks.
    foot_flat: register the foot markers with each foot flat on the floor (:func:`flat_feet`);
        default (None): when the static frames come from a standing trial, not when they are the
        first frames of a moving one.
    cutoff: low-pass cutoff (Hz) for :func:`tlem.io.prepare.prepare` of a lab-frame trial, or
        ``{"markers": ..., "forces": ...}``; None: unfiltered; default: prepare's own.
    """
    if not (np.isfinite(mass) and 20.0 <= mass <= 300.0):
        raise TlemError(f"body mass {mass} kg is outside 20-300 kg")
    with about(getattr(trial, "path", None)):  # scaling errors name the static trial
        if trial.markers is None:
            raise TlemError("the static trial has no markers", trial.path)
        if trial.frame == "lab":
            trial = prepare(trial, cutoff=cutoff)
        use = _markers_used(trial, markerset)
        markerset, names, used = use.markerset, trial.markers.names, use.used
        generic = load_dataset()
        pos_all = trial.markers.positions
        time = trial.markers.time
        notes: list[str] = []
        if use.empty:
            notes.append(f"markers of the set empty in every static frame (not used): {_names(use.empty)}")
        sel, how, from_moving_trial = _chosen_static_frames(
            trial, markerset, used, time_range, first_frames, moving_threshold, notes
        )
        if sel.size > max_frames:
            sel = sel[np.linspace(0, sel.size - 1, max_frames).round().astype(int)]
        measured = {n: pos_all[sel, names.index(n), :] for n in used}

        est = estimate_factors(markerset, measured, generic)  # its errors name the trial (``about`` above)
        notes += est.notes
        height_source = "given"
        if height is None:
            height, height_source = _stature(trial, est, notes)
        scaled = scale_dataset(generic, est.factors, hip_centre=est.hip_centre, mass_ratio=mass / specimen_mass)
        model = build_model(float(mass), float(height), scaled)
        static_lm, lm_names, lm = _landmark_fit(model, scaled, trial, markerset, used, measured, time[sel])

        fitted_pose = np.median(static_lm.coordinates, axis=0)
        if foot_flat is None:
            foot_flat = not from_moving_trial
        q_register = static_lm.q  # the static poses the markers are registered in
        if foot_flat:
            q_register = flat_feet(model, static_lm.q)
            notes.append(_foot_flat_note(model, fitted_pose))
        reg_names = [n for n in used if markerset.markers[n].is_cluster or register_landmarks]
        placement = _placement(model, markerset, used, measured, q_register, reg_names, lm, lm_names)
        ik_all = InverseKinematics(model, placement)
        static_all = ik_all.solve(np.stack([measured[n] for n in placement.names], axis=1), time[sel], q0=q_register[0])

        report = {
            "mass_kg": float(mass),
            "height_m": float(height),
            "height_source": height_source,
            "specimen_mass_kg": float(specimen_mass),
            "markerset": markerset.name,
            "markerset_file": str(markerset.path),
            "markerset_chosen": use.chosen_how,
            "static_trial": str(trial.path),
            "static_frames": how,
            "static_frames_used": int(sel.size),
            "static_prepare": trial.metadata.get("prepare"),
            **_fit_report(generic, est, static_lm, static_all),
            "registered_markers": reg_names,
            "landmark_markers": [n for n in placement.names if n not in reg_names],
            "markers_unknown": use.unknown,
            "markers_empty_in_trial": use.empty,
            "markers_of_set_absent": use.absent,
            "markers_matched_as": use.matched_as,
            **_static_pose(model, q_register, fitted_pose),
            "foot_flat": bool(foot_flat),
            "tibial_torsion_deg": tibial_torsion(est.points, generic),
            "notes": notes,
            "settings": {
                "inertia": model.settings.get("inertia_regression"),
                "muscle_scaling": "fibre and tendon slack length x element length ratio (straight-line neutral path, no wrapping); "
                "mass x body-mass ratio; PCSA x mass ratio / length ratio; pennation unchanged",
                "register_landmarks": register_landmarks,
                "ik": static_lm.settings,
            },
        }
        scaling = {
            k: report[k] for k in ("factors", "hip_centre_pelvis_m", "markerset", "specimen_mass_kg", "foot_flat")
        }
        model = dataclasses.replace(model, marker_placement=placement, settings=model.settings | {"scaling": scaling})
        return ScaledModel(
            model, placement, est, static_lm, static_all, report, calibration_report(model, model.muscles.mmodel)[0]
        )


@dataclass(frozen=True)
class _MarkersUsed:
    """The marker set for a static trial and how the trial's markers fall into it (names in the trial's spelling)."""

    markerset: MarkerSet  # under the trial's names (aliases and variant spellings resolved)
    chosen_how: str
    matched_as: dict  # set name -> trial name, where an alias or variant spelling matched
    used: list  # in the set and present in some frame
    unknown: list  # in the trial, not in the set
    empty: list  # in the set and the trial, empty in every frame
    absent: list  # in the set, not in the trial


def _markers_used(trial, markerset) -> _MarkersUsed:
    """The marker set (given, a name or file, or the best-matching shipped set) and the trial's markers in it;
    fewer than 3 usable markers is an error."""
    names = trial.markers.names
    chosen_how = "given"
    if markerset is None:
        markerset, scores = match_markerset(names, path=trial.path)
        chosen_how = "best match of the shipped sets (" + ", ".join(f"{k}: {v} names" for k, v in scores.items()) + ")"
    elif not isinstance(markerset, MarkerSet):
        markerset = load_markerset(markerset)
    lacking = markerset.lacking(names)
    matched_as = {t: m for t, m in markerset.lookup(names).items() if t != m}  # alias or variant spelling
    markerset = markerset.for_trial(names)  # aliases and variant spellings under the trial's names
    pos_all = trial.markers.positions
    present_any = {n: bool(np.isfinite(pos_all[:, i]).any()) for i, n in enumerate(names)}
    used = [n for n in names if n in markerset.markers and present_any[n]]
    unknown = [n for n in names if n not in markerset.markers]
    empty = [n for n in names if n in markerset.markers and not present_any[n]]
    absent = [n for n in markerset.markers if n not in names and markerset.markers[n].alias_of is None]
    if len(used) < 3:
        why = (
            f"it lacks {_names(lacking)}"
            if lacking
            else f"its markers are not the trial's, which has {_names(list(names))}"
        )
        raise TlemError(
            f"only {len(used)} of the trial's markers are in the marker set {markerset.name!r} ({why})", trial.path
        )
    return _MarkersUsed(markerset, chosen_how, matched_as, used, unknown, empty, absent)


def _chosen_static_frames(trial, markerset, used, time_range, first_frames, moving_threshold, notes):
    """(frame indices, how they were chosen, whether from a moving trial): in ``time_range`` if given, else by
    :func:`static_frames` (a moving trial's least-moving stretch); notes appended to ``notes``."""
    names, pos_all, time = trial.markers.names, trial.markers.positions, trial.markers.time
    pelvis_names = [n for n in used if markerset.markers[n].body == "pelvis"] or used
    excursion = _is_moving(trial, pelvis_names)
    from_moving_trial = False
    landmark_used = [n for n in used if not markerset.markers[n].is_cluster]
    if time_range is not None:
        in_range = np.flatnonzero((time >= time_range[0] - 1e-9) & (time <= time_range[1] + 1e-9))
        if in_range.size == 0:
            raise TlemError(
                f"no frames in the static time range {time_range[0]:g}–{time_range[1]:g} s (the trial "
                f"spans {time[0]:.3f}–{time[-1]:.3f} s)",
                trial.path,
            )
        local, _, frame_notes = static_frames(pos_all[in_range], time[in_range], names, landmark_used, moving=False)
        sel = in_range[local]
        how = f"frames from {time_range[0]:g} s to {time_range[1]:g} s"
        if sel.size < in_range.size:
            how += f" ({sel.size} of {in_range.size} with every landmark marker present)"
        notes += frame_notes
        return sel, how, from_moving_trial
    from_moving_trial = excursion > moving_threshold
    sel, how, frame_notes = static_frames(
        pos_all, time, names, landmark_used, moving=from_moving_trial, window=first_frames
    )
    notes += frame_notes
    if from_moving_trial:
        how = (
            f"{how} (the pelvis markers move {excursion:.2f} m over the trial, so it is not a static trial; "
            f"no static trial was given)"
        )
        notes.append("static pose taken from a moving trial: " + how)
    return sel, how, from_moving_trial


def _stature(trial, est, notes) -> tuple[float, str]:
    """The subject's height (m) when none is given, and where it came from: the trial's, else from the leg lengths (a
    note says so)."""
    height = trial.subject.get("height_m") if trial.subject else None
    if height is not None:
        return height, "the trial's subject data"
    legs = [m["subject_m"] for m in est.measurements if m["name"].startswith(("femur", "tibia"))]
    if len(legs) >= 2:
        # thigh 0.245 H, leg 0.246 H: Drillis R, Contini R. Body segment parameters. Report
        # 1166-03, New York University, 1966, as in Winter DA, Biomechanics and Motor Control
        # of Human Movement, 4th ed., Wiley 2009, Fig. 4.1.
        height = float(2 * np.mean(legs) / (0.245 + 0.246))
        how_h = "(femur + tibia length) / (0.245 + 0.246) (Drillis & Contini 1966, in Winter 2009)"
    else:
        height, how_h = GENERIC_STATURE_M, "the specimen's stature (no leg measurements)"
    height = float(np.clip(height, 1.0, 2.5))
    notes.append(
        f"no height given: stature estimated as {height:.3f} m from {how_h}; used by the inertia regression only"
    )
    return height, f"estimated from {how_h}"


def _landmark_fit(model, scaled, trial, markerset, used, measured, time):
    """IK of the static frames with the landmark markers on the scaled landmarks: (result, their names, their
    placement)."""
    lm_names = [n for n in used if not markerset.markers[n].is_cluster]
    if len(lm_names) < 3:
        raise TlemError(
            f"the static trial has only {len(lm_names)} landmark markers of {markerset.name!r}; "
            f"3 or more are needed to fit the static pose",
            trial.path,
        )
    lm = MarkerPlacement(
        tuple(lm_names),
        tuple(markerset.markers[n].body for n in lm_names),
        np.array([landmark_point(scaled, markerset.markers[n]) for n in lm_names]),
        np.array([markerset.markers[n].weight_static for n in lm_names]),
        ("landmark",) * len(lm_names),
    )
    meas_lm = np.stack([measured[n] for n in lm_names], axis=1)
    return InverseKinematics(model, lm).solve(meas_lm, time), lm_names, lm


def _foot_flat_note(model, fitted_pose) -> str:
    ci = model.coordinate_names.index
    return (
        "feet flat in the static pose: ankle and subtalar angles set so that each foot's plantar plane "
        "is horizontal before the markers are registered (the marker fit alone gave ankle "
        + ", ".join(f"{s} {np.degrees(fitted_pose[ci(f'ankle_angle_{s}')]):.1f}" for s in "rl")
        + " deg, subtalar "
        + ", ".join(f"{s} {np.degrees(fitted_pose[ci(f'subtalar_angle_{s}')]):.1f}" for s in "rl")
        + " deg)"
    )


def _placement(model, markerset, used, measured, q_register, reg_names, lm, lm_names) -> MarkerPlacement:
    """The model markers: ``reg_names`` registered on their segments in the poses ``q_register``, the other
    landmark markers on the scaled landmarks (``lm``)."""
    reg_pos = (
        register(
            model,
            q_register,
            np.stack([measured[n] for n in reg_names], axis=1),
            [markerset.markers[n].body for n in reg_names],
        )
        if reg_names
        else np.zeros((0, 3))
    )
    final_names, bodies, positions, weights, kinds = [], [], [], [], []
    for n in used:
        spec = markerset.markers[n]
        if n in reg_names:
            p, kind = reg_pos[reg_names.index(n)], "registered"
        else:
            p, kind = lm.positions[lm_names.index(n)], "landmark"
        final_names.append(n), bodies.append(spec.body), positions.append(p), weights.append(spec.weight)
        kinds.append(kind)
    return MarkerPlacement(tuple(final_names), tuple(bodies), np.array(positions), np.array(weights), tuple(kinds))


def _per_marker(result) -> dict:
    with warnings.catch_warnings():  # a marker missing in every static frame: NaN, as in the residuals
        warnings.simplefilter("ignore", RuntimeWarning)
        return {
            n: {
                "rms_mm": float(1000 * np.sqrt(np.nanmean(result.residuals[:, k] ** 2))),
                "max_mm": float(1000 * np.nanmax(result.residuals[:, k])),
            }
            for k, n in enumerate(result.marker_names)
        }


def _fit_report(generic, est, static_lm, static_all) -> dict:
    """The report's factors, measurements, hip centre and static-pose residuals (mm)."""
    lm_rms = float(np.sqrt(np.nanmean(static_lm.residuals**2)))
    return {
        "factors": {k: [float(x) for x in v] for k, v in est.factors.items()},
        "measurements": est.measurements,
        "hip_centre_pelvis_m": [float(x) for x in est.hip_centre],
        "hip_centre_tlem_scaled_m": [float(x) for x in est.factors["pelvis"] * generic.joints["hip"].centre["pelvis"]],
        "hip_centre_method": "Harrington et al. 2007, J Biomech 40:595-602 (no leg length)",
        "static_residual_landmarks_rms_mm": 1000 * lm_rms,
        "static_residual_landmarks_max_mm": float(1000 * np.nanmax(static_lm.residuals)),
        "static_residual_landmarks_per_marker": _per_marker(static_lm),
        "static_residual_all_rms_mm": float(1000 * np.sqrt(np.nanmean(static_all.residuals**2))),
        "static_residual_all_per_marker": _per_marker(static_all),
    }


def _static_pose(model, q_register, fitted_pose) -> dict:
    """The report's static pose (deg): the median of the registration poses, and of the marker fit."""
    return {
        "static_pose_deg": {
            c: float(np.degrees(v))
            for c, v in zip(
                model.coordinate_names[3:],
                np.median([model.coordinates_of(q)[3:] for q in q_register], axis=0),
                strict=False,
            )
        },
        "static_pose_marker_fit_deg": {
            c: float(np.degrees(v)) for c, v in zip(model.coordinate_names[3:], fitted_pose[3:], strict=False)
        },
    }
