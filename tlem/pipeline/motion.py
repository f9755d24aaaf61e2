"""Stages 1-4 of a gait run: the trial read and prepared, the model (scaled), the kinematics and the
inverse dynamics, as a :class:`Motion` (see :mod:`tlem.pipeline.gait` for the whole run).

1. **input** — read and prepare the trial (:mod:`tlem.io`): markers and per-foot ground reactions
   in the model frame (y up), zero-lag Butterworth filtered, stance phases and gait cycles;
2. **model** — the TLEM model scaled to the static trial (:func:`tlem.stages.calibration.scale_model`), or the
   generic one for the given mass and height, with the muscle set attached;
3. **inverse_kinematics** — marker fit over all 21 DOF (:mod:`tlem.stages.inverse_kinematics`), or coordinates
   read from a ``.mot`` (tlem's or a known OpenSim model's coordinates, converted; see
   :func:`tlem.stages.coordinates_import.read_coordinates`);
4. **inverse_dynamics** — Pinocchio RNEA with the ground reactions (:mod:`tlem.stages.inverse_dynamics`).

A scenario run reuses one Motion for the baseline and every changed model.
"""

from __future__ import annotations

import dataclasses
import time as clock
from dataclasses import dataclass, field

import numpy as np

from tlem.errors import TlemError, about
from tlem.io import prepare, read_trial
from tlem.io.events import STANCE_THRESHOLD_N
from tlem.io.opensim_setup import read_ik_setup
from tlem.io.trial import Trial
from tlem.io.trial_check import check_trial
from tlem.model.build import TlemModel
from tlem.model.load import check_body, load_model
from tlem.pipeline.results import LeadIn, Motion
from tlem.pipeline.settings import RunSettings
from tlem.stages import plausibility
from tlem.stages.body_mass import mass_from_plates
from tlem.stages.calibration import ScaledModel, scale_model
from tlem.stages.coordinates_import import read_coordinates as import_coordinates
from tlem.stages.ik_setup import apply_ik_setup
from tlem.stages.ik_setup import describe as describe_ik_setup
from tlem.stages.inverse_dynamics import inverse_dynamics, reactions_from_trial
from tlem.stages.inverse_kinematics import InverseKinematics, placement_for_trial, reweighted
from tlem.stages.usable_frames import usable_span


def _ticker(bar, description: str, total: int):
    """A callable advancing a progress task (or doing nothing without a bar)."""
    if bar is None:
        return lambda: None
    task = bar.add_task(description, total=total)
    return lambda: bar.advance(task)


def _stage_timer(timing: dict):
    def stage(name, t0, frames):
        seconds = clock.perf_counter() - t0
        timing[name] = {"seconds": seconds, "frames": int(frames),
                        "frames_per_second": frames / seconds if seconds > 0 else float("inf")}
    return stage


def scale_subject(static, mass: float, height: float | None, markerset, settings: RunSettings,
                  static_time=None) -> ScaledModel:
    """The subject's scaled model from its static trial (a path), as :func:`prepare_motion` makes it: the
    static trial filtered with the run's cutoffs (recorded in the scaling report). A batch makes it once
    per subject and gives it to each of the subject's trials (``prepare_motion(scaled=...)``)."""
    cutoffs = {"markers": settings.marker_cutoff_hz, "forces": settings.force_cutoff_hz}
    return scale_model(as_trial(static, "static"), mass, height, markerset, cutoff=cutoffs, time_range=static_time)


def as_trial(trial, what: str = "trial", **options) -> Trial:
    """``trial`` itself when it is a :class:`Trial` (lab frame; checked, :func:`tlem.io.trial_check.check_trial`,
    ``what`` naming it in the errors), else the file read (:func:`tlem.io.read_trial` with ``options``;
    ``kinetics=True``: an error without ground reactions, for a Trial as well)."""
    if not isinstance(trial, Trial):
        return read_trial(trial, **options)
    trial = check_trial(trial, what)
    if options.get("grf") is not None:
        raise TlemError("grf: a file of ground reactions goes with a .trc file; a Trial carries its own plates",
                        trial.path)
    if options.get("kinetics") and not trial.plates:
        raise TlemError("the trial has no force plates or ground reactions", trial.path)
    return trial


def input_name(trial) -> str | None:
    """How the summary's ``inputs`` name a trial: its file; a Trial built in Python by that."""
    if trial is None:
        return None
    if isinstance(trial, Trial):
        return str(trial.path) if trial.path is not None else "a Trial built in Python (no file)"
    return str(trial)


def body_mass(mass, trial, static, static_time, settings: RunSettings) -> tuple[float, dict]:
    """The run's body mass (kg) and where it came from: given (``--mass``), the trial file's subject data, else the
    static trial's force plates (:func:`tlem.stages.body_mass.mass_from_plates`); a TlemError naming ``--mass``
    when none of them gives one (no static trial, or no plates it stands on)."""
    if mass is not None:
        return float(mass), {"kg": float(mass), "source": "given"}
    if trial.subject.get("mass_kg") is not None:
        mass = trial.subject["mass_kg"]
        check_body(mass, None, trial.path)
        return float(mass), {"kg": float(mass), "source": "trial file (subject data)"}
    if static is None:
        raise TlemError("the trial gives no body mass and no static trial is given whose force plates could weigh "
                        "the subject: pass --mass KG", trial.path)
    weighed = mass_from_plates(as_trial(static, "static"), time_range=static_time, cutoff_hz=settings.force_cutoff_hz)
    check_body(weighed.mass_kg, None, static.path if isinstance(static, Trial) else static)
    return weighed.mass_kg, weighed.as_dict()


@dataclass
class _Kinematics:
    """Stages 2-3 of :func:`prepare_motion`: the model and the coordinates (time s, values as
    :attr:`tlem.stages.inverse_kinematics.IKResult.coordinates`), how they were found, and what the fit used."""

    model: TlemModel
    time: np.ndarray
    values: np.ndarray
    source: str
    scaled: ScaledModel | None = None
    scaling_report: dict | None = None
    ik_rms: np.ndarray | None = None
    ik_weights: dict | None = None
    absent: list = field(default_factory=list)  # markers of the set without any sample in the frames fitted
    time_range: tuple | None = None


def prepare_motion(trial_path, *, static=None, mass=None, height=None, markerset=None, coordinates=None, grf=None,
                   settings=None, time_range=None, bar=None, static_time=None, ik_setup=None,
                   coordinates_model=None, scaled: ScaledModel | None = None, ground: str = "plates") -> Motion:
    """Stages 1-4 (input, model, kinematics, inverse dynamics); arguments as :func:`run_gait`, and
    ``scaled``: the subject's scaled model made already (:func:`scale_subject` of the same static trial,
    mass, height, marker set, settings and static_time; not used with ``coordinates``), instead of scaling;
    ``static_time`` (start, end) s: the static frames (default: :func:`tlem.stages.calibration.static_frames`);
    ``ik_setup``: an OpenSim IK set-up file (:mod:`tlem.stages.ik_setup`; ``settings.ik_marker_weights`` override
    its weights, ``time_range`` its time range); ``coordinates_model``: the model of ``coordinates``
    (:mod:`tlem.stages.coordinates_import`; default: recognised from the file).

    Given coordinates are converted to tlem's conventions, and only the span they share with the ground
    reactions is analysed (a warning says so when that cuts the file).

    ``time_range`` is applied before inverse kinematics: only its frames are fitted, and a margin on both
    sides for inverse dynamics' filters (``margin`` below), cut off after inverse dynamics. Frames without
    markers (fewer than three of the fitted ones) are left out and named in a warning; the frames
    analysed are the longest run of consecutive frames with markers, because inverse dynamics needs a
    uniformly sampled span (:func:`tlem.stages.usable_frames.usable_span` says why no holes are
    interpolated).
    """
    settings = settings or RunSettings()
    timing: dict = {}
    warnings: list[str] = []
    stage = _stage_timer(timing)
    # time_range's margin, s: kinematics and inverse dynamics run over the range widened by it on both
    # sides and are cut to the range afterwards, so that the coordinate filter's and the derivative
    # spline's edges fall outside it. Two periods of the cut-off: on subject01 (6 Hz, 0.6-1.1 s and
    # 0.8-1.3 s) the range's joint moments then match a whole-trial run within 0.01 N·m (no margin: up
    # to 34 % of their peak); unfiltered, the quintic spline's edges need 0.1 s.
    cutoff = settings.coordinate_cutoff_hz
    margin = max(2.0 / cutoff, 0.1) if cutoff else 0.1

    # 1. input ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    if trial_path is None:
        raise TlemError("no trial given")
    setup = read_ik_setup(ik_setup) if ik_setup is not None and coordinates is None else None  # refused before the work
    # ground="predict" (issue 32): the ground reactions will come from the motion; plates, if any, are read to compare
    # ground="auto": plates where they carry a foot, predicted where it stands off them (everywhere without plates)
    raw = as_trial(trial_path, grf=grf, kinetics=ground == "plates")
    trial_name = input_name(trial_path)
    if isinstance(trial_path, Trial):
        trial_path = raw.path  # the errors name its file (None: built in Python)
    cutoffs = {"markers": settings.marker_cutoff_hz, "forces": settings.force_cutoff_hz}
    trial = prepare(raw, cutoff=cutoffs)
    warnings += list(trial.warnings)
    mass, mass_source = body_mass(mass, trial, static, static_time, settings)
    stage("input", t0, trial.markers.time.size if trial.markers is not None else 0)

    # 2. model + 3. kinematics ----------------------------------------------------------------
    t0 = clock.perf_counter()
    if coordinates is not None:
        kin = _given_coordinates(coordinates, coordinates_model, trial, mass, height, settings, ik_setup, time_range,
                                 warnings)
    else:
        kin, t0 = _fitted_coordinates(trial, raw, setup, static, static_time, mass, height, markerset, settings,
                                      cutoffs, scaled, ik_setup, time_range, margin, bar, stage, t0, warnings)
    model, scaled, scaling_report, time, values = kin.model, kin.scaled, kin.scaling_report, kin.time, kin.values
    kinematics_source, ik_rms, ik_weights, absent, time_range = (kin.source, kin.ik_rms, kin.ik_weights, kin.absent,
                                                                 kin.time_range)
    span = trial.markers.time if trial.markers is not None and trial.markers.time.size else time  # the trial's frames
    if time_range is not None and coordinates is not None:  # IK solved only the frames of time_range (+ margin)
        keep = (time >= time_range[0] - margin) & (time <= time_range[1] + margin)
        time, values = time[keep], values[keep]
    keep = None if time_range is None else (time >= time_range[0]) & (time <= time_range[1])
    if (time.size if keep is None else int(keep.sum())) < 10:
        count = time.size if keep is None else int(keep.sum())
        where = "" if time_range is None else (f" in {time_range[0]:g}–{time_range[1]:g} s (the trial's frames run "
                                               f"{span[0]:.3f}–{span[-1]:.3f} s)")
        raise TlemError(f"only {count} frames to analyse{where}; the run needs at least 10", trial_path)
    stage("inverse_kinematics", t0, time.size)  # the frames fitted (or imported), margins included

    # 4. inverse dynamics ------------------------------------------------------------------------
    t0 = clock.perf_counter()
    reactions = reactions_from_trial(trial, time)
    if not reactions and (ground == "plates" or (ground == "auto" and raw.plates)):  # plates that carry no foot
        raise no_reactions_error(raw, mass, warnings)
    with about(coordinates if coordinates is not None else trial.path):
        idr = inverse_dynamics(model, time, values, reactions, cutoff_hz=settings.coordinate_cutoff_hz,
                               progress=_ticker(bar, "inverse dynamics", time.size))
    stage("inverse_dynamics", t0, time.size)
    lead_in = None
    if keep is not None:
        # the lead-in: the margin before the range, at least 0.1 s (2.5 time constants of IFDO's 40 ms stages) for the
        # activation state to forget its cold start; its first frames carry the filter's edge, which the state forgets
        # too (on subject01 the range's activations then match a whole-trial run within 0.05-0.11 at its first frame,
        # against 0.25 from a cold start, and within 0.01-0.03 five frames later)
        lead = (time >= time_range[0] - margin) & (time < time_range[0])
        if lead.any():
            lead_in = LeadIn(time[lead], idr.q[lead], idr.v[lead], idr.tau[lead])
    if keep is not None and not keep.all():  # the margins cut off: every later stage sees time_range's frames
        external = idr.external[keep] if len(idr.external) == len(keep) else idr.external  # JointForces
        idr = dataclasses.replace(idr, time=idr.time[keep], coordinates=idr.coordinates[keep], q=idr.q[keep],
                                  v=idr.v[keep], a=idr.a[keep], tau=idr.tau[keep], external=external,
                                  residual_force=idr.residual_force[keep], residual_moment=idr.residual_moment[keep])
        time = time[keep]
        reactions = reactions_from_trial(trial, time)
        ik_rms = None if ik_rms is None else ik_rms[keep]
    inputs = {"trial": trial_name, "static": input_name(static),
              "coordinates": None if coordinates is None else str(coordinates), "grf": grf,
              "ik_setup": None if ik_setup is None else str(ik_setup), "coordinates_model": coordinates_model,
              "markerset": markerset, "mass_kg": mass, "mass": mass_source, "height_m": model.height, "ik_marker_weights": ik_weights,
              "time_range_s": None if time_range is None else [float(time_range[0]), float(time_range[1])],
              "markers_without_samples": absent}
    return Motion(trial, model, scaled, time, idr, reactions, float(mass), inputs, kinematics_source, ik_rms,
                  scaling_report, timing, warnings, lead_in)


def _given_coordinates(coordinates, coordinates_model, trial, mass, height, settings, ik_setup, time_range,
                       warnings) -> _Kinematics:
    """Stage 3 from a coordinates file: converted to tlem's conventions on the generic model scaled to the mass and
    height, cut to the span the ground reactions cover (a warning says so)."""
    model = load_model(mass=mass, height=height)
    with about(coordinates):
        time, values, imported = import_coordinates(coordinates, model, coordinates_model)
    kinematics_source = f"coordinates from {coordinates} ({imported['model_label']}, {imported['recognised_by']})"
    if imported["sign_changes"]:
        warnings.append(f"coordinates of {imported['model_label']}: sign changed to tlem's for "
                        f"{', '.join(imported['sign_changes'])}")
    if imported["dropped"]:
        warnings.append(f"coordinates tlem has no joint for, not used: {', '.join(imported['dropped'])}")
    if settings.ik_marker_weights:
        warnings.append("marker weights ignored: the coordinates are given, no inverse kinematics is run")
    if ik_setup is not None:
        warnings.append(f"IK set-up {ik_setup} ignored: the coordinates are given, no inverse kinematics is run")
    feet = [load.time for load in trial.feet.values()]
    if feet:  # only the span covered by both the coordinates and the ground reactions
        lo, hi = max(time[0], min(t[0] for t in feet)), min(time[-1], max(t[-1] for t in feet))
        keep = (time >= lo - 1e-9) & (time <= hi + 1e-9)
        # said only where it cuts the frames asked for (the whole file, or the --time window)
        asked = (time[0], time[-1]) if time_range is None else (max(time[0], time_range[0]), min(time[-1], time_range[1]))
        if asked[0] < lo - 1e-9 or asked[1] > hi + 1e-9:
            warnings.append(f"coordinates {time[0]:.2f}–{time[-1]:.2f} s, ground reactions "
                            f"{min(t[0] for t in feet):.2f}–{max(t[-1] for t in feet):.2f} s: analysed only "
                            f"{max(lo, asked[0]):.2f}–{min(hi, asked[1]):.2f}, where both exist")
        time, values = time[keep], values[keep]
    return _Kinematics(model, time, values, kinematics_source, time_range=time_range)


def _fitted_coordinates(trial, raw, setup, static, static_time, mass, height, markerset, settings, cutoffs, scaled,
                        ik_setup, time_range, margin, bar, stage, t0, warnings) -> tuple[_Kinematics, float]:
    """Stages 2-3 from markers: the subject's model scaled (or ``scaled``, made already), the markers placed and
    weighted (or an IK set-up's tasks), the frames of ``time_range`` (widened by ``margin``) with markers fitted by
    inverse kinematics; and the clock's start of the inverse kinematics stage (``t0``, for ``stage``)."""
    if trial.markers is None:
        raise TlemError("the trial has no markers for inverse kinematics (or give --coordinates)", trial.path)
    if static is None:
        warnings.append("no static trial given: the model is scaled from the walking trial's first frames")
    scaled_here = scaled is None  # else the subject's model made once for its trials (a batch)
    if scaled_here:
        tick = _ticker(bar, "scaling", 1)
        # the static trial is filtered as the walk is: the run's cutoffs, recorded in the scaling report
        scaled = scale_subject(static, mass, height, markerset, settings, static_time) if static is not None \
            else scale_model(raw, mass, height, markerset, cutoff=cutoffs, time_range=static_time)
        tick()
    model = scaled.model
    scaling_report = scaled.report
    try:
        placement, left_out = placement_for_trial(model, trial.markers.names, None)
    except TlemError as error:
        raise TlemError(error.message, trial.path) from None
    tasks = {}
    if setup is None:
        with about(trial.path):
            placement, weight_zero = reweighted(placement, settings.ik_marker_weights)
    else:
        with about(ik_setup):
            placement, tasks, setup_notes = apply_ik_setup(setup, placement, model, settings.ik_marker_weights)
        weight_zero = setup_notes["markers_weight_zero"]
        warnings += describe_ik_setup(setup_notes)[1:]
        if time_range is None and setup.time_range is not None:
            time_range = setup.time_range
    if weight_zero:
        warnings.append(f"markers left out by a weight of 0: {', '.join(weight_zero)}")
    stage("scaling", t0, int(scaled_here))  # 0 frames: the given scaled model was used
    t0 = clock.perf_counter()
    ik = InverseKinematics(model, placement, limit_margin=np.deg2rad(settings.ik_limit_margin_deg),
                           coordinate_tasks=tasks)
    index = [trial.markers.names.index(n) for n in placement.names]
    measured = trial.markers.positions[:, index, :]
    marker_time = trial.markers.time
    window = None
    if time_range is not None:
        # --time cuts the work before IK, to the range widened by the filters' margin (above)
        if not np.any((marker_time >= time_range[0]) & (marker_time <= time_range[1])):
            raise TlemError(f"the time range {time_range[0]:g}–{time_range[1]:g} s holds no frame of the trial "
                            f"({marker_time[0]:.3f}–{marker_time[-1]:.3f} s)", trial.path)
        window = (marker_time >= time_range[0] - margin) & (marker_time <= time_range[1] + margin)
        if time_range[0] < marker_time[0] - 1e-9 or time_range[1] > marker_time[-1] + 1e-9:
            warnings.append(f"the time range {time_range[0]:g}–{time_range[1]:g} s reaches past the trial's frames "
                            f"({marker_time[0]:.3f}–{marker_time[-1]:.3f} s): only the frames inside it are analysed")
    try:  # frames without markers: the longest stretch of frames with markers (usable_span says why)
        frames, skipped = usable_span(measured, marker_time, window)
    except TlemError as error:
        raise TlemError(error.message, trial.path) from None
    if skipped:
        warnings.append(skipped)
    tick = _ticker(bar, "inverse kinematics", len(frames))  # frame indices (usable_span)
    with about(trial.path):
        result = ik.solve(measured[frames], marker_time[frames], progress=lambda i, n: tick())
    time, values = result.time, result.coordinates
    kinematics_source = "inverse kinematics from markers"
    ik_rms = result.rms
    # a marker of the set without a single sample in the fitted frames took no part in the fit: say so (the
    # weights stay the set's, which the check of markers per segment reads; the summary lists them apart)
    absent = [n for n, k in zip(placement.names, range(measured.shape[1]), strict=False)
              if not np.isfinite(measured[frames][:, k]).any()]
    ik_weights = {n: float(w) for n, w in zip(placement.names, placement.weights, strict=False)}
    if absent:
        warnings.append(f"markers of the marker set without any sample in the frames analysed, so not in the fit: "
                        f"{', '.join(absent)}")
    if left_out.get("not_in_model"):
        warnings.append(f"markers not used: {', '.join(left_out['not_in_model'])}")
    return _Kinematics(model, time, values, kinematics_source, scaled, scaling_report, ik_rms, ik_weights, absent,
                       time_range), t0


def no_reactions_error(raw, mass: float, warnings=()) -> TlemError:
    """Why no foot has a ground reaction, naming the file that holds the plates (the .mot, not the .trc): no
    plates; forces that are not numbers or zero in every sample; forces no human makes (units, scales); or
    stances no foot could be given (why: the run's ``warnings`` on stances, which an error leaves unprinted)."""
    source = raw.metadata.get("grf_file") or raw.path
    if not raw.plates:
        return TlemError("no ground reactions on the feet: the gait run needs force plates (none in the file)", source)
    vertical = [np.abs(np.asarray(p.vertical_force, float)) for p in raw.plates]
    finite = [v[np.isfinite(v)] for v in vertical]
    if not any(v.size for v in finite):
        return TlemError(f"the ground reactions of {len(raw.plates)} plates are not numbers (NaN) in every sample "
                         "(a corrupt analog scale, ANALOG:SCALE or GEN_SCALE?)", source)
    peak = max(float(v.max()) for v in finite if v.size)
    if peak <= STANCE_THRESHOLD_N:
        return TlemError(f"the ground reactions are {peak:.3g} N at most in every sample (zero, or under the "
                         f"{STANCE_THRESHOLD_N:g} N of a foot on a plate): no foot loads a plate", source)
    weight = mass * plausibility.G
    if peak / weight > plausibility.IMPOSSIBLE_PEAK_BW:
        return TlemError(f"a plate force of {peak / weight:.3g} times body weight ({mass:g} kg): no human movement "
                         f"comes near {plausibility.IMPOSSIBLE_PEAK_BW:g} (plate units, scales or calibration?), so no "
                         "stance was given a foot", source)
    why = [w for w in warnings if "stance" in w]
    said = "; ".join(why[:3]) + (f"; and {len(why) - 3} more" if len(why) > 3 else "")
    return TlemError("no ground reactions on the feet: the plates' stances could be given to no foot ("
                     + (f"why: {said}" if said else "foot markers missing or far from the centres of pressure") + ")",
                     source)


def poorly_measured_frames(motion: Motion) -> dict:
    """Per side, the frames whose pelvis or leg segments lack markers (:func:`tlem.stages.plausibility.poorly_measured`)
    with the markers inverse kinematics weighted; none without markers or weights."""
    trial, placement = motion.trial, motion.model.marker_placement
    weights = motion.inputs.get("ik_marker_weights") or {}
    if trial.markers is None or placement is None or not weights:
        return {side: np.zeros(motion.time.size, bool) for side in ("r", "l")}
    body = dict(zip(placement.names, placement.bodies, strict=False))
    used = {n: body[n] for n, w in weights.items() if w > 0 and n in body}
    return plausibility.poorly_measured(motion.time, trial.markers.time, trial.markers.positions,
                                        list(trial.markers.names), used)


def unmeasured_frames(motion: Motion, filter_period_s: float = 0.0) -> np.ndarray:
    """(n,) bool: the frames in which the pelvis or a leg segment of either side lacks markers
    (:func:`poorly_measured_frames`), and those within ``filter_period_s`` (one period of the coordinate filter's
    cut-off) of one: the zero-lag filter spreads the jump where a segment loses its markers that far, as it does at
    the recording's ends (:func:`tlem.pipeline.gait._recording_edges`)."""
    poor = poorly_measured_frames(motion)
    mask = poor["r"] | poor["l"]
    if not mask.any() or filter_period_s <= 0.0:
        return mask
    lost = np.sort(motion.time[mask])  # the nearest lost frame from its two neighbours in time: O(n log n) memory-free
    k = np.searchsorted(lost, motion.time)
    before = np.abs(motion.time - lost[np.clip(k - 1, 0, lost.size - 1)])
    after = np.abs(lost[np.clip(k, 0, lost.size - 1)] - motion.time)
    return np.minimum(before, after) <= filter_period_s + 1e-9


def motion_findings(motion: Motion, filter_period_s: float = 0.0) -> list:
    """The plausibility checks (:mod:`tlem.stages.plausibility`) of a prepared motion: inverse kinematics,
    markers per segment, ground reactions against the body weight, pelvis residuals (judged where the motion is
    measured: :func:`unmeasured_frames` with ``filter_period_s``)."""
    findings = plausibility.ik_findings(motion.ik_rms)
    trial, model = motion.trial, motion.model
    weights = motion.inputs.get("ik_marker_weights") or {}
    placement = model.marker_placement
    if trial.markers is not None and placement is not None and weights:
        body = dict(zip(placement.names, placement.bodies, strict=False))
        used = {n: body[n] for n, w in weights.items() if w > 0 and n in body}
        findings += plausibility.marker_findings(motion.time, trial.markers.time, trial.markers.positions,
                                                 list(trial.markers.names), used)
    vertical = np.array([r.force[:, 1] for r in motion.reactions]).reshape(len(motion.reactions), motion.time.size)
    grf = trial.metadata.get("grf_file")
    findings += [dataclasses.replace(f, path=grf) for f in plausibility.ground_findings(motion.time, vertical, motion.mass)]
    findings += plausibility.residual_findings(motion.dynamics.residual_force, motion.dynamics.residual_moment,
                                               motion.mass, motion.time, unmeasured_frames(motion, filter_period_s))
    return findings
