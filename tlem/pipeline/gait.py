"""The gait run: measured walking to joint angles, moments, muscle forces and joint contact forces.

Stages (each a function of plain data, timed and reported in the summary):

1-4. **input, model, inverse_kinematics, inverse_dynamics** — :func:`tlem.pipeline.motion.prepare_motion`
   (a :class:`tlem.pipeline.motion.Motion`);
5. **muscle_paths** (:mod:`tlem.stages.muscle_solve`) — lengths, lengthening velocities, moment arms of all 332
   elements per frame, and of the hip capsule lines;
6. **load_sharing** — one QP per frame (:mod:`muscles.sharing`, dual Newton; energy criterion and IFDO
   bounds by default, thesis ch. 5) on the balanced coordinates (per leg hip 3, knee, ankle), the capsule's
   moments taken off first; then **feasibility** (:mod:`tlem.stages.feasibility`): per frame and leg, the
   smallest reserve any muscle forces within the bounds need (an LP), frames flagged;
7. **contact_forces** (:mod:`tlem.stages.contact_forces`) — muscle and ligament forces on the bones
   (:mod:`muscles.reactions`, the patella held by the patellar ligament), ground reactions, gravity and
   inertia through RNEA: the force of the proximal on the distal segment at the hip, knee (tibiofemoral),
   patellofemoral and ankle joints, in the distal segment's frame and in %BW; the physeal moment (thesis
   ch. 6.2.6). The torques left on the balanced coordinates must equal the reserves: checked every frame.

The stages compute; :func:`tlem.output.gait.write_results` writes a run's folder.
"""

from __future__ import annotations

import dataclasses
import os
import time as clock

import numpy as np
import pandas as pd

import tlem
from muscles.activation_dynamics import ActivationDynamics
from muscles.hill import N_PER_CM2
from muscles.sharing import LoadSharing, SharingSettings
from tlem.errors import TlemError
from tlem.io.trial import Trial
from tlem.model.ligament_set import TlemLigaments, build_ligament_model
from tlem.model.strength import strength_report, with_strength
from tlem.pipeline import gait_summary
from tlem.pipeline.arguments import check_run_arguments
from tlem.pipeline.complete_cycles import complete_cycles
from tlem.pipeline.cycle_views import add_cycle_views
from tlem.pipeline.emg import emg_comparison
from tlem.pipeline.judged_peaks import contact_peaks, run_verdict
from tlem.pipeline.motion import (
    _stage_timer,
    _ticker,
    motion_findings,
    poorly_measured_frames,
    prepare_motion,
    scale_subject,
    unmeasured_frames,
)
from tlem.pipeline.progress import compiling
from tlem.pipeline.results import GaitResults, Motion
from tlem.pipeline.settings import GaitSettings, RunSettings
from tlem.stages import plausibility
from tlem.stages.contact_forces import joint_contact_forces
from tlem.stages.feasibility import feasibility
from tlem.stages.ground_prediction import (
    ROOT,
    WEAK_RESIDUAL_STRENGTH,
    band_limited,
    combined_reactions,
    compare_with_plates,
    contact_actuators,
    dynamics_with,
    filters_reactions,
    predicted_reactions,
    unmeasured_stance,
    weak_residual_loads,
)
from tlem.stages.muscle_solve import (
    FrameArms,
    compile_path_kernels,
    compile_sharing_kernels,
    ligament_loads,
    load_sharing,
    muscle_paths,
    solve_load_sharing,
)

__all__ = ["GaitResults", "Motion", "run_gait", "prepare_motion", "scale_subject", "solve_muscles", "motion_findings"]

G = 9.81
#: The free flyer's six equations in the load sharing with predicted ground reactions (local frame of the pelvis).
ROOT_NAMES = ("pelvis_force_x", "pelvis_force_y", "pelvis_force_z", "pelvis_moment_x", "pelvis_moment_y",
              "pelvis_moment_z")


# Below this reserve weight (cost per N·m, the criterion's normalised units) the reserves compete with the muscles,
# whose marginal cost is about 20 there (docs/validation/load_sharing.md: the default 1e4 is about 500 times it).
RESERVE_WEIGHT_WARN = 100.0


def _warm_up(sharing, lead, mu, pm, balanced, ligaments, dt: float) -> dict | None:
    """Run the load sharing over a time range's lead-in frames (:class:`tlem.pipeline.motion.LeadIn`) so that its
    IFDO state at the range's first frame is the walk's; the lead-in's forces are discarded. Returns what the
    summary records (None without a lead-in)."""
    if lead is None or lead.time.size == 0:
        return None
    lead_paths = muscle_paths(mu, lead.q, lead.v, balanced)
    lead_moments = lead.tau[:, balanced]
    if ligaments is not None:
        lead_moments = lead_moments - ligament_loads(ligaments, pm, lead.q, lead.v).tau[:, balanced]
    sharing.solve_trial(lead_paths.arms, lead_moments, lead_paths.lengths, lead_paths.velocities, dt)
    return {"frames": int(lead.time.size), "start_s": float(lead.time[0]), "end_s": float(lead.time[-1]),
            "why": "the frames before the time range (from its inverse-dynamics margin) solved first and discarded, "
                   "so that IFDO's activation state at the range's first frame is not a cold start"}


def _recording_edges(trial, settings: RunSettings) -> tuple[float, float, float] | None:
    """(first, last, width) s: the recording's first and last marker frames, and one period of the coordinate
    filter's cut-off, within which of either end the zero-lag filter's and the derivative spline's edges make the
    accelerations, and so the moments, unreliable; None without markers or a filter."""
    markers = getattr(trial, "markers", None)
    if markers is None or not settings.coordinate_cutoff_hz:
        return None
    return float(markers.time[0]), float(markers.time[-1]), settings.coordinate_filter_period_s


def _edge_reserves(events, time, edges) -> dict:
    """How many of the frames with a reserve lie at the recording's edges (:func:`_recording_edges`): reported
    beside the count, not removed from it."""
    if edges is None or not len(time):
        return {}
    first, last, width = edges
    near = (time < first + width) | (time > last - width)
    frames = {e["frame"] for e in events}
    return {"frames_with_reserve_over_1Nm_at_recording_edges": int(sum(bool(near[k]) for k in frames)),
            "recording_edge_s": width}


def sharing_settings(settings: RunSettings) -> SharingSettings:
    """The muscle layer's load-sharing settings for a gait run's settings (the one place they are mapped)."""
    return SharingSettings(criterion=settings.criterion, bounds=settings.bounds,
                           sigma=settings.sigma_n_cm2 * N_PER_CM2, reserve_report=settings.reserve_report_nm,
                           passive_cap=settings.passive_cap, passive_strain=settings.passive_strain,
                           passive_pe_sh=settings.passive_pe_sh, passive_pe_xm=settings.passive_pe_xm,
                           use_force_velocity=settings.use_force_velocity,
                           dynamics=ActivationDynamics(*settings.activation_time_constants_s),
                           reserve_linear=settings.reserve_weight, ifdo_step=settings.ifdo_step_s,
                           tendon=settings.tendon)


def _progress():
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description:<20}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                    TimeRemainingColumn(), transient=True)


def run_gait(trial: Trial | str | os.PathLike | None = None, settings: GaitSettings | RunSettings | None = None,
             **fields) -> GaitResults:
    """Run the whole pipeline on one trial: read it, scale TLEM 2.0 to the subject, inverse kinematics and dynamics,
    muscle paths, load sharing, joint contact forces and the plausibility checks (the module text has the stages).

    Parameters
    ----------
    trial
        the walking trial: a file (C3D, or .trc with its ``_grf.mot``/.xml beside it, or CSV) or a
        :class:`tlem.io.trial.Trial` in the lab frame (built in Python, or read with :func:`tlem.io.read_trial`).
    settings
        :class:`tlem.pipeline.settings.GaitSettings`: the subject (static trial, mass, height, marker set), the
        files beside the trial, the time range, and how the run computes (its ``run``, a
        :class:`RunSettings`); a RunSettings alone stands for ``GaitSettings(run=settings)``.
    fields
        GaitSettings fields by name (``static=``, ``mass=``, ``time_range=``, ``progress=``...), set on
        ``settings``: the keyword call of the command line and of earlier versions. Among them ``grf``: a ground
        reaction file, or ``"auto"`` (the default: the plates where they carry a foot, predicted from the motion where
        a foot stands off them), ``"plates"`` (the plates only), ``"predict"`` (predicted in every frame: contact
        actuators in the load sharing, :func:`solve_muscles`; the trial's own plates, if any, only compared);
        ``emg``: EMG channel -> model muscle beside the shipped label table (:func:`tlem.stages.emg.parse_mapping`),
        the EMG being compared when the trial has analog channels.

    Returns
    -------
    GaitResults
        every stage's results (:class:`tlem.pipeline.results.GaitResults`); ``summary`` is what ``summary.json``
        holds.
    """
    gait = GaitSettings.of(settings, **fields)
    ground, grf = "auto", gait.grf  # issue 32: the plates where they carry a foot, predicted where a foot stands off them
    if isinstance(grf, str) and grf in ("predict", "plates", "auto"):
        ground, grf = grf, None
    time_range = check_run_arguments(trial, static=gait.static, mass=gait.mass, height=gait.height,
                                     markerset=gait.markerset, coordinates=gait.coordinates, grf=grf,
                                     settings=gait.run, time_range=gait.time_range)
    bar = _progress() if gait.progress else None
    if bar is not None:
        bar.start()
    try:
        motion = prepare_motion(trial, static=gait.static, mass=gait.mass, height=gait.height,
                                markerset=gait.markerset, coordinates=gait.coordinates, grf=grf, settings=gait.run,
                                time_range=time_range, bar=bar, static_time=gait.static_time, ik_setup=gait.ik_setup,
                                coordinates_model=gait.coordinates_model, ground=ground)
        return solve_muscles(motion, settings=gait.run, bar=bar, emg=gait.emg, ground=ground)
    finally:
        if bar is not None:
            bar.stop()


def solve_muscles(motion: Motion, *, settings=None, muscles=None, hill_parameters=None, bar=None,
                  emg: dict[str, str] | None = None, ground: str | dict = "plates") -> GaitResults:
    """Stages 5-7 (muscle paths, load sharing, contact forces) on a prepared :class:`Motion`, and the
    trial's EMG beside the model's neural input (:mod:`tlem.stages.emg`) when channels map to muscles.

    ``emg``: {channel: muscle} given by the user (``tlem run --emg CHANNEL=MUSCLE``); channels with
    common labels (``RGAS``, ``R GMED``) map by :data:`tlem.stages.emg.LABELS` without it.

    ``muscles`` (a :class:`tlem.model.muscle_set.TlemMuscles` on the same skeleton) and
    ``hill_parameters`` (:class:`muscles.hill.HillParameters`) replace the model's own, for
    scenarios (weakness, tendon transfer, lengthening).

    ``ground``: ``"plates"`` (the measured ground reactions, in the inverse dynamics) or ``"predict"`` (issue 32:
    contact actuators under the feet, :mod:`tlem.stages.ground_prediction`, join the muscles in the load sharing
    and balance the pelvis's six equations; the inverse dynamics is redone with the predicted reactions, and the
    measured ones, if any, are only compared with them in the summary's ``ground_reactions``); a dict: shared
    (:func:`_ground_mode`)."""
    requested, (ground, unmeasured) = ground, _ground_mode(motion, ground)
    settings = RunSettings() if settings is None else settings
    if not isinstance(settings, RunSettings):
        raise TlemError(f"solve_muscles: settings must be a tlem.pipeline.settings.RunSettings, got {settings!r}")
    started = clock.perf_counter()
    timing = dict(motion.timing)
    warnings = list(motion.warnings)
    stage = _stage_timer(timing)
    model, trial, time, idr, reactions, mass = (motion.model, motion.trial, motion.time, motion.dynamics,
                                                 motion.reactions, motion.mass)
    # with predicted ground reactions the motion's checks (ground reactions, pelvis residuals) are made on the predicted
    # ones, after the load sharing
    findings = motion_findings(motion, settings.coordinate_filter_period_s) if ground in ("plates", "shared") else []
    plausibility.raise_errors(findings, trial.path)
    n = time.size
    dt = float(np.median(np.diff(time)))

    model, strength = _subject_strength(model, settings, muscles, hill_parameters)

    # 5. muscle paths ------------------------------------------------------------------------------
    mu = muscles if muscles is not None else model.muscles
    pm = model.pin_model
    balanced = [model.coordinate_names.index(c) for c in settings.balanced]
    n_el = len(mu.names)
    paths = _muscle_paths(mu, pm, idr, balanced, bar, stage)

    # 6. load sharing ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    params = mu.run_parameters(settings, hill_parameters)
    ligaments, capsule = _capsule_loads(model, settings, idr)
    ground_summary: dict = dict(requested) if isinstance(requested, dict) else {"source": "measured (plates)", "grf": requested}
    if ground in ("predict", "auto"):
        idr, reactions, extra, ground_summary = _share_with_predicted_ground(
            motion, idr, reactions, paths, params, ligaments, settings, balanced, dt, stage, t0, bar, unmeasured)
        findings += extra
        # the muscles then share the joint moments of those reactions as they share the plates' (no lead-in: its
        # frames have no predicted reactions, so IFDO starts from IDO bounds)
        motion = dataclasses.replace(motion, dynamics=idr, reactions=reactions, lead_in=None)
        t0, shared, sharing, moments, lead_in = _share_with_measured_ground(
            motion, idr, paths, params, ligaments, capsule, mu, pm, settings, balanced, dt, stage, clock.perf_counter(), bar)
        structure = sharing.structure
    else:
        t0, shared, sharing, moments, lead_in = _share_with_measured_ground(
            motion, idr, paths, params, ligaments, capsule, mu, pm, settings, balanced, dt, stage, t0, bar)
        structure = sharing.structure
    findings += plausibility.sharing_findings(shared.summary.get("status_counts", {}), n,
                                              shared.summary.get("not_solved_frames", 0))
    plausibility.raise_errors(findings, trial.path)
    feasible = _feasibility(paths, moments, shared, settings, structure, stage)

    # 7. contact forces ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    joint_loads = joint_contact_forces(model, mu, paths, idr, shared.forces, reactions,
                                       progress=_ticker(bar, "contact forces", n), ligaments=ligaments)
    contact = joint_loads.forces
    check = np.abs(joint_loads.remaining[:, balanced] - shared.reserves).max(axis=1)
    stage("contact_forces", t0, n)
    del paths, joint_loads  # no stage after needs them: a long recording's tables and ranking are made without them
    edges, lost = _recording_edges(trial, settings), unmeasured_frames(motion, settings.coordinate_filter_period_s)
    findings += plausibility.contact_findings(time, contact, mass, edges, lost)  # lost: the motion not measured
    plausibility.raise_errors(findings, trial.path)
    warnings += plausibility.messages(findings) + _sharing_warnings(settings, check, moments)

    results = _tables(model, mu, time, idr, shared, contact, settings, mass, ligaments, feasible)
    weight = mass * G
    cycles = complete_cycles(trial, str(ground_summary["grf"] if ground == "shared" else ground), time, reactions, poorly_measured_frames(motion))
    results.emg, emg_summary = emg_comparison(trial, mu, params, shared, time, cycles, emg, settings.bounds == "ifdo")
    peaks, stance_peaks, feasible_peaks = contact_peaks(trial, time, contact, feasible, cycles, weight)
    verdict = run_verdict(peaks, stance_peaks, shared, feasible, settings, idr, reactions, weight, n, ground_summary, ~lost)
    total = clock.perf_counter() - started + sum(v["seconds"] for v in motion.timing.values())
    summary = {
        "tlem_version": tlem.__version__,
        "software": gait_summary.software(),
        "inputs": motion.inputs,
        "kinematics": motion.kinematics_source,
        "settings": settings.as_dict(),
        "strength": gait_summary.strength_section(settings, model, strength),
        "load_sharing": {**shared.summary, "lead_in": lead_in or gait_summary.NO_LEAD_IN},
        "model": gait_summary.model_section(model, n_el),
        "scaling": motion.scaling_report,
        "trial": gait_summary.trial_section(trial, time, dt, cycles, ground_summary.get("predicted_frames")),
        "timing": timing | {"total": {"seconds": total, "frames": int(n), "frames_per_second": n / total}},
        "verdict": verdict,
        "peak_contact_force_bw": peaks,
        "peak_contact_force_bw_per_stance": stance_peaks,
        "peak_contact_force_bw_without_infeasible_frames": feasible_peaks,
        "feasibility": feasible.summary(time),
        "reserves": gait_summary.reserves_section(shared.reserve_events, _edge_reserves(shared.reserve_events, time,
                                                                                         edges)),
        "equilibrium_check_max_Nm": float(check.max()),
        "ground_reactions": ground_summary,
        "ligaments": gait_summary.ligaments_section(ligaments, settings.balanced, balanced),
        "emg": emg_summary,
        "pelvis_residuals_max": gait_summary.pelvis_residuals(idr),
        "ik_rms_m": gait_summary.ik_rms(motion.ik_rms),
        "units": gait_summary.UNITS,
        "conventions": gait_summary.CONVENTIONS,
        "warnings": warnings,
        "plausibility": gait_summary.findings_section(findings),
    }
    results = dataclasses.replace(results, summary=summary, q=idr.q, model=model, scaled=motion.scaled,
                                  ground_reactions=reactions)
    return add_cycle_views(results)  # the shown cycles, stance peaks, muscle ranking (summary's muscle_ranking)


def _subject_strength(model, settings: RunSettings, muscles, hill_parameters):
    """(model, strength report or None): the subject's strength (tlem.model.strength), the model's PCSA and element
    masses for the whole run; the specimen's model as it is."""
    if settings.strength == "specimen":
        return model, None
    if muscles is not None or hill_parameters is not None:
        raise TlemError(f"settings: strength {settings.strength!r} changes the model's PCSA; a scenario's muscles "
                        f"or Hill parameters start from the specimen's (strength 'specimen')")
    strong = with_strength(model, settings.strength)
    return strong, strength_report(model, strong, settings.sigma_n_cm2)


def _muscle_paths(mu, pm, idr, balanced, bar, stage):
    """Stage 5: the path kernels compiled (timed apart, first run only), then every element's paths per frame."""
    n = idr.q.shape[0]
    t0 = clock.perf_counter()
    with compiling(bar, "the muscle path kernels (first run only, 5–15 s)"):
        compile_path_kernels(mu, pm, idr.q[0], idr.v[0])
    stage("muscle_paths_first_call", t0, 1)
    t0 = clock.perf_counter()
    paths = muscle_paths(mu, idr.q, idr.v, balanced, progress=_ticker(bar, "muscle paths", n), compress_arms=True)
    stage("muscle_paths", t0, n)
    return paths


def _capsule_loads(model, settings: RunSettings, idr):
    """(the capsule lines' loads per frame or None, the capsule): with settings.hip_ligaments, the capsule's moments
    R^T F are what the muscles need not produce (its lines rebuilt for another neutral strain)."""
    capsule = model.ligaments
    if not settings.hip_ligaments:
        return None, capsule
    if capsule is None:
        raise TlemError("settings: hip_ligaments is on, but the model has no hip capsule ligaments")
    if settings.hip_capsule_strain != RunSettings().hip_capsule_strain:
        capsule = TlemLigaments(build_ligament_model(model, settings.hip_capsule_strain), model.pin_model)
    return ligament_loads(capsule, model.pin_model, idr.q, idr.v), capsule


def _feasibility(paths, moments, shared, settings: RunSettings, structure, stage):
    """Whether the muscles can balance the moments within the bounds the load sharing used: an LP per leg and frame
    (:mod:`tlem.stages.feasibility`), timed."""
    t0 = clock.perf_counter()
    feasible = feasibility(paths.arms, moments, shared.f_low, shared.f_up, shared.reserves, settings.balanced,
                           threshold_nm=settings.reserve_report_nm, structure=structure, forces=shared.forces)
    stage("feasibility", t0, paths.arms.shape[0])
    return feasible


def _sharing_warnings(settings: RunSettings, check, moments) -> list[str]:
    """A reserve weight the muscles compete with, and an equilibrium check above its tolerance."""
    out = []
    if settings.reserve_weight < RESERVE_WEIGHT_WARN:
        out.append(f"reserve weight {settings.reserve_weight:g} per N·m is within a few times a muscle's cost (about "
                   f"20): the reserves carry moments the muscles could, and the muscle and contact forces are too "
                   f"low; the default {RunSettings().reserve_weight:g} uses a reserve only where the muscles cannot")
    if check.max() > max(settings.equilibrium_check_tolerance_nm, 1e-6 * np.abs(moments).max()):
        out.append(f"equilibrium check: torques left on the balanced coordinates differ from the reserves by up "
                   f"to {check.max():.2e} N·m")
    return out


def _share_with_measured_ground(motion, idr, paths, params, ligaments, capsule, mu, pm, settings, balanced, dt, stage,
                                t0, bar):
    """The load sharing of the balanced coordinates' moments (the measured ground reactions in the inverse dynamics),
    the capsule's moments taken off, IFDO warmed up over the motion's lead-in. Returns (t0, shared, sharing, moments,
    lead_in)."""
    n = motion.time.size
    sharing = load_sharing(params, paths, sharing_settings(settings), settings.balanced)
    moments = idr.tau[:, balanced]
    if ligaments is not None:
        moments = moments - ligaments.tau[:, balanced]
    stage("load_sharing_setup", t0, 1)
    t0 = clock.perf_counter()
    with compiling(bar, "the load-sharing kernels (first run only, 5–15 s)"):
        compile_sharing_kernels(sharing, paths, moments, dt)
    stage("load_sharing_first_call", t0, 2)
    t0 = clock.perf_counter()
    tick = _ticker(bar, "load sharing", 1)
    lead_in = None if settings.bounds != "ifdo" else _warm_up(
        sharing, motion.lead_in, mu, pm, balanced, capsule if ligaments is not None else None, dt)
    shared = solve_load_sharing(sharing, paths, moments, dt, reset=lead_in is None)
    tick()
    stage("load_sharing", t0, n)
    return t0, shared, sharing, moments, lead_in

def _ground_mode(motion, ground: str | dict) -> tuple[str, dict | None]:
    """The ground reactions a run uses (issue 32): ``"auto"`` becomes ``"plates"`` where the plates carry every
    stance of the window, else stays (with, per side, the frames a foot stands off the plates,
    :func:`tlem.stages.ground_prediction.unmeasured_stance`); ``"plates"`` and ``"predict"`` stay. A dict is
    ``"shared"``: the motion carries another run's reactions, measured and predicted (its ``dynamics`` and
    ``reactions``), and the dict is that run's ``summary["ground_reactions"]`` (a scenario's baseline,
    :mod:`tlem.pipeline.scenarios`)."""
    if isinstance(ground, dict):
        return "shared", None
    if ground not in ("plates", "predict", "auto"):
        raise TlemError(f"solve_muscles: ground must be 'plates', 'predict' or 'auto', got {ground!r}")
    if ground != "auto":
        return ground, None
    try:
        unmeasured = unmeasured_stance(motion)
    except ValueError as error:  # the floor is found from the feet's motion (as contact_actuators does): none in it
        raise TlemError(str(error), motion.trial.path) from None
    return ("auto" if any(v.any() for v in unmeasured.values()) else "plates"), unmeasured


def _share_with_predicted_ground(motion, idr, reactions, paths, params, ligaments, settings, balanced, dt, stage, t0,
                                 bar, unmeasured=None):
    """The ground reactions predicted by a load sharing with contact actuators under the feet (issue 32,
    :mod:`tlem.stages.ground_prediction`; the pelvis's six equations balanced by the contact forces), filtered as the
    plates' are (:func:`tlem.stages.ground_prediction.band_limited`, ``settings.force_cutoff_hz``), and the inverse
    dynamics redone with them. Returns (idr, reactions, findings on the predicted motion, the summary's
    ``ground_reactions``); the caller shares the muscles over those reactions' moments. ``unmeasured`` (``--grf
    auto``, from :func:`_ground_mode`): the plates where they carry a foot, the contacts elsewhere; None: the
    contacts everywhere."""
    model, trial, time, mass = motion.model, motion.trial, motion.time, motion.mass
    measured_where_carried = unmeasured is not None
    n, n_el = time.size, paths.arms.shape[1]
    try:
        prediction = contact_actuators(model, idr, balanced, reactions if measured_where_carried and reactions else None,
                                       unmeasured)  # no plates at all: every frame predicted
    except ValueError as error:
        raise TlemError(str(error), trial.path) from None
    coords = prediction.coords
    if isinstance(paths.arms, FrameArms):  # muscles are internal forces: no moment arm on the free flyer
        arms = paths.arms.with_leading_zeros(len(ROOT))
        structure = arms.structure(1e-9)
    else:
        arms = np.zeros((n, n_el, len(coords)))
        arms[:, :, len(ROOT):] = paths.arms
        structure = np.any(np.abs(arms) > 1e-9, axis=0)
    moments_all = prediction.tau0[:, coords]
    if ligaments is not None:
        moments_all = moments_all - ligaments.tau[:, coords]
    sharing = LoadSharing(params, structure, sharing_settings(settings),
                          list(ROOT_NAMES) + list(settings.balanced), prediction.structure)
    stage("contact_load_sharing_setup", t0, 1)
    t0 = clock.perf_counter()
    tick = _ticker(bar, "ground reactions", 1)
    shared = sharing.solve_trial(arms, moments_all, paths.lengths, paths.velocities, dt, contacts=prediction.rows)
    tick()
    stage("contact_load_sharing", t0, n)
    measured = reactions
    reactions = band_limited(predicted_reactions(prediction, shared.contact_forces), 1.0 / dt,
                             settings.force_cutoff_hz, prediction.floor_y)
    if measured_where_carried:
        reactions = combined_reactions(reactions, measured, {s_: ~v for s_, v in prediction.enabled.items()})
    idr = dynamics_with(model, idr, reactions)
    findings = motion_findings(dataclasses.replace(motion, dynamics=idr, reactions=reactions),
                               settings.coordinate_filter_period_s)
    root_reserves = shared.reserves[:, :len(ROOT)]
    weak = weak_residual_loads(prediction, shared.contact_forces)
    summary = {
        "grf": "auto" if measured_where_carried else "predict",
        "source": ("measured (plates) where they carry a foot, predicted where it stands off them (--grf auto; contact actuators in "
                   "the load sharing, tlem.stages.ground_prediction)" if measured_where_carried else
                   "predicted (contact actuators in the load sharing, tlem.stages.ground_prediction)"),
        "predicted_frames": {s_: v.astype(int).tolist() for s_, v in prediction.enabled.items()},
        "weak_pelvis_residual_max": {"force_N": float(np.abs(weak[:, :3]).max()),
                                     "moment_Nm": float(np.abs(weak[:, 3:]).max()),
                                     "strength": WEAK_RESIDUAL_STRENGTH,
                                     "used": prediction.weak_residuals},
        "floor_y_m": prediction.floor_y, "floor_velocity_m_s": prediction.belt.tolist(),
        "contact_points": list(prediction.points.names),
        "contact_settings": dataclasses.asdict(prediction.points.settings),
        "contact_load_sharing": {"frames_per_second": shared.summary["timing"]["frames_per_second"],
                                 "status_counts": shared.summary.get("status_counts")},
        "filter": {"cutoff_hz": settings.force_cutoff_hz, "as": "the plates' (force_cutoff_hz, zero-lag Butterworth)",
                   "applied": filters_reactions(settings.force_cutoff_hz, 1.0 / dt, n)},
        # what the contacts left to the pelvis: its reserves plus the weak residuals (before the filter)
        "pelvis_reserve_max": {"force_N": float(np.abs(root_reserves[:, :3] + weak[:, :3]).max()),
                               "moment_Nm": float(np.abs(root_reserves[:, 3:] + weak[:, 3:]).max())},
        "against_plates": (compare_with_plates(time, reactions, measured, mass * G)
                           if measured and not measured_where_carried else []),
        **({"unmeasured_stance_frames": {s_: int(v.sum()) for s_, v in unmeasured.items()}}
           if measured_where_carried else {}),
    }
    return idr, reactions, findings, summary

def _tables(model, mu, time, idr, shared, contact, settings, mass, ligaments, feasible) -> GaitResults:
    """The run's tables (pandas, indexed by time s): coordinates (deg, m), moments, muscle forces, activations, neural
    input, contact forces (with each leg's infeasible flags and minimal reserve), reserves, capsule line forces."""
    index = pd.Index(time, name="time")
    names = model.coordinate_names
    coords = idr.coordinates.copy()
    coords[:, 3:] = np.rad2deg(coords[:, 3:])
    coordinates = pd.DataFrame(coords, index=index, columns=list(names))
    moment_cols = {}
    for j, name in enumerate(names):
        if j < 3:
            moment_cols[f"pelvis_residual_f{'xyz'[j]}_N"] = idr.residual_force[:, j]
        elif j < 6:
            moment_cols[f"pelvis_residual_m{'xyz'[j - 3]}_Nm"] = idr.residual_moment[:, j - 3]
        else:
            moment_cols[f"{name}_moment"] = idr.tau[:, j]
    moments = pd.DataFrame(moment_cols, index=index)
    mu_names = list(mu.names)
    # the load sharing's arrays themselves, not copies (3 x 2.7 kB per frame; nothing changes them after)
    forces = pd.DataFrame(shared.forces, index=index, columns=mu_names, copy=False)
    activations = pd.DataFrame(shared.activations, index=index, columns=mu_names, copy=False)
    neural = (pd.DataFrame(shared.neural_input, index=index, columns=mu_names, copy=False)
              if settings.bounds == "ifdo" else None)
    weight = mass * G
    cols = {}
    for name, values in contact.items():
        if values.ndim == 1:
            cols[f"{name}_N"] = values
            continue
        unit = "Nm" if name.startswith("physeal") else "N"
        for a, axis in enumerate("xyz"):
            cols[f"{name}_{axis}_{unit}"] = values[:, a]
        if not name.startswith("physeal"):
            cols[f"{name}_bw"] = np.linalg.norm(values, axis=1) / weight * 100
    contact_forces = pd.DataFrame(cols, index=index)
    for c, label in enumerate(feasible.labels):  # per component (leg): 1 where no forces within the bounds balance it
        contact_forces[f"infeasible_{label}"] = feasible.infeasible[:, c].astype(float)
        contact_forces[f"min_reserve_{label}_Nm"] = feasible.min_reserve_nm[:, c]
    reserves = pd.DataFrame(shared.reserves, index=index, columns=[f"{c}_reserve" for c in settings.balanced])
    ligament_forces = None if ligaments is None else pd.DataFrame(ligaments.forces, index=index,
                                                                  columns=list(ligaments.names))
    return GaitResults(coordinates, moments, forces, activations, neural, contact_forces, reserves, {},
                       ligament_forces=ligament_forces)


