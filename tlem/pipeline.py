"""The gait run: measured walking to joint angles, moments, muscle forces and joint contact forces.

Stages (each a function of plain data, timed and reported in the summary):

1. **input** — read and prepare the trial (:mod:`tlem.io`): markers and per-foot ground reactions
   in the model frame (y up), zero-lag Butterworth filtered, stance phases and gait cycles;
2. **model** — the TLEM model scaled to the static trial (:func:`tlem.scaling.scale_model`), or the
   generic one for the given mass and height, with the muscle set attached;
3. **inverse_kinematics** — marker fit over all 21 DOF (:mod:`tlem.kinematics`), or coordinates
   read from a ``.mot`` (tlem's coordinate names and signs; see :func:`read_coordinates`);
4. **inverse_dynamics** — Pinocchio RNEA with the ground reactions (:mod:`tlem.dynamics`);
5. **muscle_paths** — lengths, lengthening velocities, moment arms of all 332 elements per frame;
6. **load_sharing** — one ProxSuite QP per frame (:mod:`muscles.sharing`; energy criterion and IFDO
   bounds by default, thesis ch. 5) on the balanced coordinates (per leg hip 3, knee, ankle);
7. **contact_forces** — muscle forces on the bones (:mod:`muscles.reactions`, the patella held by the
   patellar ligament), ground reactions, gravity and inertia through RNEA: the force of the
   proximal on the distal segment at the hip, knee (tibiofemoral), patellofemoral and ankle
   joints, in the distal segment's frame and in %BW; the physeal moment (thesis ch. 6.2.6). The
   torques left on the balanced coordinates must equal the reserves: checked every frame.
"""

from __future__ import annotations

import json
import platform
import time as clock
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from muscles import MuscleData, compute_paths
from muscles.hill import N_PER_CM2
from muscles.reactions import RigidLink, muscle_loads
from tlem.errors import TlemError
from tlem.outputs import atomic_folder, json_default

G = 9.81
BERGMANN_2001_PEAK_BW = 238.0  # Bergmann et al. 2001, J Biomech 34:859: average patient, walking ~4 km/h
BALANCED_DEFAULT = tuple(f"{c}_{s}" for s in "rl" for c in ("hip_flexion", "hip_adduction", "hip_rotation",
                                                               "knee_angle", "ankle_angle"))
CONTACT_JOINTS = {  # name -> (Pinocchio joint whose data.f is the reaction, distal body)
    "hip": ("hip_rotation", "femur"), "knee": ("knee_angle", "tibia"), "ankle": ("ankle_angle", "talus"),
}


def patellar_links(model) -> list[RigidLink]:
    """The patellar ligaments: rigid links from each driven patella to its tibial tuberosity."""
    return [RigidLink(f"patella_{s}_driven", c.ligament_patella, f"tibia_{s}", c.ligament_tibia)
            for s, c in model.patella.items()]


@dataclass
class RunSettings:
    """Every setting of a gait run, with its default (all written to summary.json)."""

    criterion: str = "energy"
    bounds: str = "ifdo"
    sigma_n_cm2: float = 45.0  # thesis ch. 5.2.4
    balanced: tuple[str, ...] = BALANCED_DEFAULT  # thesis ch. 5.2.5
    coordinate_cutoff_hz: float = 6.0
    marker_cutoff_hz: float = 6.0
    force_cutoff_hz: float = 6.0
    reserve_report_nm: float = 1.0
    # F_pe <= 1 x F_max: Winters & Stark's exponential reaches F_max at its strain PExm and is not
    # defined beyond; short distal vastus elements exceed it at swing-phase knee flexion.
    passive_cap: float | None = 1.0
    use_force_velocity: bool = True
    # Boone & Azen's active ranges (the model's limits) are exceeded in weight-bearing gait (ankle
    # dorsiflexion beyond 12.6 deg, hip extension beyond 12.1 deg in late stance): inverse
    # kinematics gets this margin on every joint range so that it does not clamp the walk.
    ik_limit_margin_deg: float = 15.0
    # marker name -> IK weight in place of the marker set's (0: leave the marker out); empty: the set's
    ik_marker_weights: dict = field(default_factory=dict)
    # (patellar, achilles) tendon lengthening, m. Thesis ch. 4.3-4.4 lengthens both by 5 cm for TLEM
    # 1.0 so that the Hill model's strength curves peak where in vivo ones do, and recommends such an
    # adaptation whenever the dataset is used in a 1-D Hill model. For TLEM 2.0 the same criteria give
    # other amounts (docs/validation/strength.md): +5 cm patellar puts the knee-extension peak at 66 deg
    # (in vivo near 60); +2 cm Achilles puts the plantar-flexion peak at 9 deg dorsiflexion (thesis:
    # near 10) where +5 cm would leave the short soleus fibres almost no force.
    tendon_lengthening_m: tuple[float, float] = (0.05, 0.02)
    equilibrium_check_tolerance_nm: float = 1e-6

    def as_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


@dataclass
class GaitResults:
    """Results of a gait run; tables are pandas DataFrames indexed by time (s)."""

    coordinates: object  # DataFrame, deg (angles) and m
    moments: object  # DataFrame, N·m (joint moments, internal, coordinate signs); pelvis residuals
    muscle_forces: object  # DataFrame, N
    activations: object  # DataFrame, 0..1
    neural_input: object | None
    contact_forces: object  # DataFrame: <joint>_<side>_f{x,y,z} N in the distal segment frame, _bw %BW
    reserves: object  # DataFrame, N·m
    summary: dict
    q: np.ndarray = field(repr=False, default=None)
    model: object = field(repr=False, default=None)
    scaled: object = field(repr=False, default=None)  # tlem.scaling.ScaledModel when scaled here
    ground_reactions: list = field(repr=False, default_factory=list)


def read_coordinates(path, model) -> tuple[np.ndarray, np.ndarray]:
    """Time (n,) and the 21 coordinates (n, 21; m, rad) from a ``.mot``/``.sto`` with tlem's
    coordinate names (angles in degrees when ``inDegrees=yes``). Missing coordinates are zero;
    a missing ``pelvis_ty`` is the neutral standing height."""
    from tlem.io.opensim import read_table

    table = read_table(path)
    degrees = table.header.get("inDegrees", "no").lower() == "yes"
    time = table.data[:, 0]
    values = np.zeros((time.size, 21))
    values[:, 1] = model.neutral_pelvis_height
    found = 0
    for j, name in enumerate(model.coordinate_names):
        if name in table.names:
            x = table.column(name).astype(float)
            values[:, j] = np.deg2rad(x) if degrees and j >= 3 else x
            found += 1
    if found < 10:
        raise TlemError(f"only {found} of the 21 coordinates found (names as `tlem info` lists them)", path)
    return time, values


def _progress():
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    return Progress(TextColumn("{task.description:<20}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
                    TimeRemainingColumn(), transient=True)


def run_gait(trial_path=None, *, static=None, mass: float | None = None, height: float | None = None,
             markerset=None, coordinates=None, grf=None, settings: RunSettings | None = None,
             time_range: tuple[float, float] | None = None, progress: bool = True) -> GaitResults:
    """Run the whole pipeline on one trial; see the module docstring.

    Parameters
    ----------
    trial_path: the walking trial (C3D, or .trc with its ``_grf.mot``/.xml beside it, or CSV).
    static: a static trial for scaling; default: scale from the walking trial's first frames.
    mass: body mass (kg); default: the trial's subject mass (required if the file has none).
    height: stature (m), for the inertia regression.
    markerset: marker-set name or TOML file (default: the best-matching shipped set).
    coordinates: a ``.mot`` of coordinates to use instead of inverse kinematics.
    settings: :class:`RunSettings`.
    time_range: (start, end) s to analyse (default: the frames with markers and kinematics).
    progress: show a progress bar per stage (rich).
    """
    settings = settings or RunSettings()
    bar = _progress() if progress else None
    if bar is not None:
        bar.start()
    try:
        return _run(trial_path, static, mass, height, markerset, coordinates, grf, settings, time_range, bar)
    finally:
        if bar is not None:
            bar.stop()


def _ticker(bar, description: str, total: int):
    """A callable advancing a progress task (or doing nothing without a bar)."""
    if bar is None:
        return lambda: None
    task = bar.add_task(description, total=total)
    return lambda: bar.advance(task)


@dataclass
class Motion:
    """Stages 1-4 of a run: the prepared trial, the model, the kinematics and the inverse dynamics.

    A scenario (tlem.analyses.scenarios) reuses one Motion for the baseline and every changed model:
    the measured kinematics and joint moments stay the same (the thesis's if-then assumption).
    """

    trial: object
    model: object
    scaled: object
    time: np.ndarray
    dynamics: object  # tlem.dynamics.InverseDynamicsResult
    reactions: list
    mass: float
    inputs: dict
    kinematics_source: str
    ik_rms: np.ndarray | None
    scaling_report: dict | None
    timing: dict
    warnings: list


def _run(trial_path, static, mass, height, markerset, coordinates, grf, settings, time_range, bar):
    motion = prepare_motion(trial_path, static=static, mass=mass, height=height, markerset=markerset,
                            coordinates=coordinates, grf=grf, settings=settings, time_range=time_range, bar=bar)
    return solve_muscles(motion, settings=settings, bar=bar)


def prepare_motion(trial_path, *, static=None, mass=None, height=None, markerset=None, coordinates=None, grf=None,
                   settings=None, time_range=None, bar=None) -> Motion:
    """Stages 1-4 (input, model, kinematics, inverse dynamics); arguments as :func:`run_gait`."""
    import tlem
    from tlem.dynamics import inverse_dynamics, reactions_from_trial
    from tlem.io import prepare, read_trial

    settings = settings or RunSettings()
    timing: dict = {}
    warnings: list[str] = []
    stage = _stage_timer(timing)

    # 1. input ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    if trial_path is None:
        raise TlemError("no trial given")
    raw = read_trial(trial_path, grf=grf, kinetics=True)
    trial = prepare(raw, cutoff={"markers": settings.marker_cutoff_hz, "forces": settings.force_cutoff_hz})
    warnings += list(trial.warnings)
    if mass is None:
        mass = trial.subject.get("mass_kg")
        if mass is None:
            raise TlemError("the trial gives no body mass: pass --mass KG", trial.path)
    stage("input", t0, trial.markers.time.size if trial.markers is not None else 0)

    # 2. model + 3. kinematics ----------------------------------------------------------------
    t0 = clock.perf_counter()
    from tlem.muscle_set import attach_muscles

    scaling_report = None
    scaled = None
    if coordinates is not None:
        model = tlem.load_model(mass=mass, height=height)
        time, values = read_coordinates(coordinates, model)
        kinematics_source = f"coordinates from {coordinates}"
        ik_rms = None
        ik_weights = None
        if settings.ik_marker_weights:
            warnings.append("marker weights ignored: the coordinates are given, no inverse kinematics is run")
    else:
        from tlem.kinematics import InverseKinematics, placement_for_trial, reweighted
        from tlem.scaling import scale_model

        if trial.markers is None:
            raise TlemError("the trial has no markers for inverse kinematics (or give --coordinates)", trial.path)
        static_trial = read_trial(static) if static is not None else raw
        if static is None:
            warnings.append("no static trial given: the model is scaled from the walking trial's first frames")
        tick = _ticker(bar, "scaling", 1)
        scaled = scale_model(static_trial, mass, height, markerset)
        tick()
        model = attach_muscles(scaled.model)
        scaling_report = scaled.report
        placement, left_out = placement_for_trial(model, trial.markers.names, None)
        placement, weight_zero = reweighted(placement, settings.ik_marker_weights)
        if weight_zero:
            warnings.append(f"markers left out by a weight of 0: {', '.join(weight_zero)}")
        stage("scaling", t0, 1)
        t0 = clock.perf_counter()
        ik = InverseKinematics(model, placement, limit_margin=np.deg2rad(settings.ik_limit_margin_deg))
        index = [trial.markers.names.index(n) for n in placement.names]
        measured = trial.markers.positions[:, index, :]
        tick = _ticker(bar, "inverse kinematics", 1)
        result = ik.solve(measured, trial.markers.time)
        tick()
        time, values = result.time, result.coordinates
        kinematics_source = "inverse kinematics from markers"
        ik_rms = result.rms
        ik_weights = {n: float(w) for n, w in zip(placement.names, placement.weights)}
        if left_out.get("not_in_model"):
            warnings.append(f"markers not used: {', '.join(left_out['not_in_model'])}")
    if time_range is not None:
        keep = (time >= time_range[0]) & (time <= time_range[1])
        time, values = time[keep], values[keep]
    if time.size < 10:
        raise TlemError(f"only {time.size} frames to analyse", trial_path)
    stage("inverse_kinematics", t0, time.size)

    # 4. inverse dynamics ------------------------------------------------------------------------
    t0 = clock.perf_counter()
    reactions = reactions_from_trial(trial, time)
    if not reactions:
        raise TlemError("no ground reactions on the feet: the gait run needs force plates", trial.path)
    idr = inverse_dynamics(model, time, values, reactions, cutoff_hz=settings.coordinate_cutoff_hz,
                           progress=_ticker(bar, "inverse dynamics", time.size))
    stage("inverse_dynamics", t0, time.size)
    inputs = {"trial": str(trial_path), "static": None if static is None else str(static),
              "coordinates": None if coordinates is None else str(coordinates), "grf": grf,
              "markerset": markerset, "mass_kg": mass, "height_m": model.height, "ik_marker_weights": ik_weights}
    return Motion(trial, model, scaled, time, idr, reactions, float(mass), inputs, kinematics_source, ik_rms,
                  scaling_report, timing, warnings)


def _stage_timer(timing: dict):
    def stage(name, t0, frames):
        seconds = clock.perf_counter() - t0
        timing[name] = {"seconds": seconds, "frames": int(frames),
                        "frames_per_second": frames / seconds if seconds > 0 else float("inf")}
    return stage


def solve_muscles(motion: Motion, *, settings=None, muscles=None, hill_parameters=None, bar=None) -> "GaitResults":
    """Stages 5-7 (muscle paths, load sharing, contact forces) on a prepared :class:`Motion`.

    ``muscles`` (a :class:`tlem.muscle_set.TlemMuscles` on the same skeleton) and
    ``hill_parameters`` (:class:`muscles.hill.HillParameters`) replace the model's own, for
    scenarios (weakness, tendon transfer, lengthening).
    """
    import tlem
    from muscles.sharing import LoadSharing, SharingSettings

    settings = settings or RunSettings()
    started = clock.perf_counter()
    timing = dict(motion.timing)
    warnings = list(motion.warnings)
    stage = _stage_timer(timing)
    model, trial, time, idr, reactions, mass = (motion.model, motion.trial, motion.time, motion.dynamics,
                                                 motion.reactions, motion.mass)
    n = time.size
    dt = float(np.median(np.diff(time)))

    # 5. muscle paths ------------------------------------------------------------------------------
    mu = muscles if muscles is not None else model.muscles
    pm = model.pin_model
    t0 = clock.perf_counter()  # the first call compiles the numba kernel (or loads it from its cache)
    compute_paths(mu.mmodel, MuscleData(mu.mmodel), pm, pm.createData(), idr.q[0], idr.v[0])
    stage("muscle_paths_first_call", t0, 1)
    t0 = clock.perf_counter()
    balanced = [model.coordinate_names.index(c) for c in settings.balanced]
    n_el = len(mu.names)
    lengths = np.empty((n, n_el))
    velocities = np.empty((n, n_el))
    arms = np.empty((n, n_el, len(balanced)))
    mdata, data = MuscleData(mu.mmodel), pm.createData()
    # what the contact-force stage needs of the paths, kept so that it need not compute them again
    unit_wrenches = np.empty((n,) + mdata.unit_wrenches.shape)
    body_rotations = np.empty((n,) + mdata.body_rotations.shape)
    body_translations = np.empty((n,) + mdata.body_translations.shape)
    tick = _ticker(bar, "muscle paths", n)
    for k in range(n):
        tick()
        compute_paths(mu.mmodel, mdata, pm, data, idr.q[k], idr.v[k])
        lengths[k] = mdata.lengths
        velocities[k] = mdata.velocities
        arms[k] = mdata.moment_arms[:, balanced]
        unit_wrenches[k] = mdata.unit_wrenches
        body_rotations[k] = mdata.body_rotations
        body_translations[k] = mdata.body_translations
    stage("muscle_paths", t0, n)

    # 6. load sharing ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    params = hill_parameters if hill_parameters is not None else mu.hill_parameters()
    params = params.with_tendon_lengthening(mu.tendon_lengthening(*settings.tendon_lengthening_m))
    structure = np.any(np.abs(arms) > 1e-9, axis=0)
    sharing = LoadSharing(params, structure, SharingSettings(criterion=settings.criterion, bounds=settings.bounds,
                                                             sigma=settings.sigma_n_cm2 * N_PER_CM2,
                                                             reserve_report=settings.reserve_report_nm,
                                                             passive_cap=settings.passive_cap,
                                                             use_force_velocity=settings.use_force_velocity),
                          coordinate_names=settings.balanced)
    moments = idr.tau[:, balanced]
    stage("load_sharing_setup", t0, 1)
    # Two untimed frames compile the numba kernels of the activation dynamics (or load their cache);
    # solve_trial starts again from the initial state.
    t0 = clock.perf_counter()
    for k in (0, 1):
        sharing.solve_frame(arms[k], moments[k], lengths[k], velocities[k], dt)
    stage("load_sharing_first_call", t0, 2)
    t0 = clock.perf_counter()
    tick = _ticker(bar, "load sharing", 1)
    shared = sharing.solve_trial(arms, moments, lengths, velocities, dt)
    tick()
    stage("load_sharing", t0, n)

    # 7. contact forces ------------------------------------------------------------------------------
    t0 = clock.perf_counter()
    from tlem.dynamics import ground_reaction_forces

    links = patellar_links(model)
    contact = {}
    for s in "rl":
        for joint in ("hip", "knee", "ankle", "patellofemoral"):
            contact[f"{joint}_{s}"] = np.zeros((n, 3))
        contact[f"patellar_ligament_{s}"] = np.zeros(n)
        contact[f"physeal_moment_{s}"] = np.zeros((n, 3))
    remaining = np.zeros((n, 21))
    check = np.zeros(n)
    joint_ids = {f"{j}_{s}": pm.getJointId(f"{pin_joint}_{s}") for j, (pin_joint, _) in CONTACT_JOINTS.items() for s in "rl"}
    gt = model.dataset.landmarks["femur"]["greater_trochanter"]
    tick = _ticker(bar, "contact forces", n)
    for k in range(n):
        tick()
        pin.forwardKinematics(pm, data, idr.q[k])
        mdata.unit_wrenches[:] = unit_wrenches[k]
        mdata.body_rotations[:] = body_rotations[k]
        mdata.body_translations[:] = body_translations[k]
        loads = muscle_loads(mu.mmodel, mdata, pm, data, idr.q[k], shared.forces[k], links)
        fext = ground_reaction_forces(model, data, reactions, k)
        fext = [a + b for a, b in zip(fext, loads.fext)]
        tau = pin.rnea(pm, data, idr.q[k], idr.v[k], idr.a[k], fext) - loads.tau_driven
        remaining[k] = tau
        check[k] = np.abs(tau[balanced] - shared.reserves[k]).max()
        for name, jid in joint_ids.items():
            # data.f[j]: force of the parent on the child subtree, joint frame = distal body's axes
            contact[name][k] = data.f[jid].linear
        for s in "rl":
            patella_name = f"patella_{s}_driven"
            contact[f"patellar_ligament_{s}"][k] = loads.link_tension[patella_name]
            # patellofemoral: force of the femur on the patella, in the patella frame
            b = mu.mmodel.body_names.index(patella_name)
            contact[f"patellofemoral_{s}"][k] = mdata.body_rotations[b].T @ loads.hinge_force[patella_name]
            hip_centre = model.joint_centres()[f"hip_{s}"][f"femur_{s}"]
            gt_side = gt if s == "r" else gt * np.array([1, 1, -1])
            lever = 0.5 * (gt_side - hip_centre)  # femur frame (thesis ch. 6.2.6)
            contact[f"physeal_moment_{s}"][k] = np.cross(lever, contact[f"hip_{s}"][k])
    stage("contact_forces", t0, n)
    if check.max() > max(settings.equilibrium_check_tolerance_nm, 1e-6 * np.abs(moments).max()):
        warnings.append(f"equilibrium check: torques left on the balanced coordinates differ from the reserves by up "
                        f"to {check.max():.2e} N·m")

    results = _tables(model, mu, time, idr, shared, contact, remaining, settings, mass)
    weight = mass * G
    cycles = {s: [c for c in trial.cycles if c.side == side] for s, side in (("r", "right"), ("l", "left"))}
    peaks, stance_peaks = {}, {}
    for joint in ("hip", "knee"):
        for s in "rl":
            magnitude = np.linalg.norm(contact[f"{joint}_{s}"], axis=1) / weight * 100
            per_cycle = []
            for c in cycles[s]:
                inside = (time >= c.start) & (time <= c.end)
                if inside.sum() > 0.9 * (c.end - c.start) / dt:
                    per_cycle.append(float(magnitude[inside].max()))
            peaks[f"{joint}_{s}"] = per_cycle
            per_stance = []
            for st in trial.stances:
                inside = (time >= st.start) & (time <= st.end)
                if st.side == {"r": "right", "l": "left"}[s] and inside.any():
                    per_stance.append({"start_s": st.start, "end_s": st.end, "complete": st.start_observed and st.end_observed,
                                       "peak_bw": float(magnitude[inside].max())})
            stance_peaks[f"{joint}_{s}"] = per_stance
    total = clock.perf_counter() - started + sum(v["seconds"] for v in motion.timing.values())
    summary = {
        "tlem_version": tlem.__version__,
        "software": {"python": platform.python_version(), "pinocchio": pin.__version__,
                     "numpy": np.__version__, **_versions()},
        "inputs": motion.inputs,
        "kinematics": motion.kinematics_source,
        "settings": settings.as_dict(),
        "load_sharing": shared.summary,
        "model": model.settings | {"elements": n_el},
        "scaling": motion.scaling_report,
        "trial": {"frames": int(n), "start_s": float(time[0]), "end_s": float(time[-1]), "dt_s": dt,
                  "rotation_lab_to_model": np.asarray(trial.metadata.get("rotation_lab_to_model", np.eye(3))).tolist(),
                  "prepare": trial.metadata.get("prepare"),
                  "cycles": {s: [{"start_s": c.start, "end_s": c.end, "foot_off_s": c.foot_off} for c in cycles[s]]
                             for s in "rl"}},
        "timing": timing | {"total": {"seconds": total, "frames": int(n), "frames_per_second": n / total}},
        "peak_contact_force_bw": peaks,
        "peak_contact_force_bw_per_stance": stance_peaks,
        "reserves": {"events": shared.reserve_events,
                     "frames_with_reserve_over_1Nm": int(len({e["frame"] for e in shared.reserve_events}))},
        "equilibrium_check_max_Nm": float(check.max()),
        "pelvis_residuals_max": {"force_N": np.abs(idr.residual_force).max(axis=0).tolist(),
                                 "moment_Nm": np.abs(idr.residual_moment).max(axis=0).tolist()},
        "ik_rms_m": None if motion.ik_rms is None else {"mean": float(np.nanmean(motion.ik_rms)),
                                                        "max": float(np.nanmax(motion.ik_rms))},
        "units": {"angles": "deg", "moments": "N·m", "forces": "N", "contact_force_bw": "% body weight"},
        "conventions": {"joint_moments": "internal net moments, positive in the coordinate's positive direction",
                        "contact_forces": "force of the proximal on the distal segment at the joint centre, in the "
                                          "distal segment's frame (hip: on the femur, femur frame); patellofemoral: "
                                          "femur on patella, patella frame",
                        "physeal_moment": "r x F_hip, r from the hip centre to midway between hip centre and greater "
                                          "trochanter (femur frame), thesis ch. 6.2.6"},
        "warnings": warnings,
    }
    results.summary = summary
    results.q = idr.q
    results.model = model
    results.scaled = motion.scaled
    results.ground_reactions = reactions
    return results


def _versions() -> dict:
    out = {}
    for name in ("proxsuite", "scipy", "ezc3d", "meshcat"):
        try:
            module = __import__(name)
            out[name] = getattr(module, "__version__", "unknown")
        except ImportError:
            pass
    return out


def _tables(model, mu, time, idr, shared, contact, remaining, settings, mass) -> GaitResults:
    import pandas as pd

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
    forces = pd.DataFrame(shared.forces, index=index, columns=mu_names)
    activations = pd.DataFrame(shared.activations, index=index, columns=mu_names)
    neural = pd.DataFrame(shared.neural_input, index=index, columns=mu_names) if settings.bounds == "ifdo" else None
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
    reserves = pd.DataFrame(shared.reserves, index=index, columns=[f"{c}_reserve" for c in settings.balanced])
    return GaitResults(coordinates, moments, forces, activations, neural, contact_forces, reserves, {})


def write_results(results: GaitResults, out: Path) -> Path:
    """Write the run's folder atomically (a temporary folder renamed into place when complete)."""
    from tlem.io.opensim import write_table

    out = Path(out)
    with atomic_folder(out) as tmp:
        s = results.summary
        common = {"tlem_version": s["tlem_version"], "trial": s["inputs"]["trial"]}
        time = results.coordinates.index.to_numpy()
        write_table(tmp / "coordinates.mot", time, results.coordinates,
                    {**common, "units": "degrees for angles, m for pelvis_t*",
                     "signs": "flexion, adduction, internal rotation, knee flexion, dorsiflexion, inversion, lumbar extension positive"},
                    in_degrees=True)
        write_table(tmp / "moments.sto", time, results.moments,
                    {**common, "units": "N m (joint moments), N (pelvis residual forces); world frame for pelvis residuals",
                     "signs": "internal net joint moments, positive in the coordinate's positive direction"})
        write_table(tmp / "muscle_forces.sto", time, results.muscle_forces,
                    {**common, "units": "N (element tension)", "criterion": s["settings"]["criterion"],
                     "bounds": s["settings"]["bounds"]})
        write_table(tmp / "activations.sto", time, results.activations, {**common, "units": "activation 0..1"})
        if results.neural_input is not None:
            write_table(tmp / "neural_input.sto", time, results.neural_input, {**common, "units": "neural input 0..1 (IFDO)"})
        write_table(tmp / "contact_forces.sto", time, results.contact_forces,
                    {**common, "units": "N and % body weight (_bw); physeal moment N m",
                     "frames": "force of the proximal on the distal segment, in the distal segment frame (hip: femur, knee: "
                               "tibia, ankle: talus); patellofemoral: femur on patella in the patella frame",
                     "signs": "x anterior, y superior, z right (left side: z right as well, mirrored segment frames)"})
        write_table(tmp / "reserves.sto", time, results.reserves, {**common, "units": "N m"})
        (tmp / "summary.json").write_text(json.dumps(s, indent=1, default=json_default) + "\n")
        _plots(results, tmp)
        _viewer_file(results, tmp)
        if results.scaled is not None:
            from tlem.scaling import save_scaled

            save_scaled(results.scaled, tmp / "model")
    return out


def _viewer_file(results: GaitResults, folder: Path) -> None:
    """``viewer.npz`` for ``tlem view RESULTS_DIR`` (tlem.viz.ViewerResults)."""
    from tlem.viz import ViewerResults, save_results

    grf = {}
    for gr in results.ground_reactions:
        cop = np.where(np.isfinite(gr.cop), gr.cop, 0.0)
        grf[gr.side] = {"force": gr.force, "cop": cop}
    contact = {}
    for joint in ("hip", "knee"):
        for s in "rl":
            cols = [f"{joint}_{s}_{a}_N" for a in "xyz"]
            contact[f"{joint}_{s}"] = results.contact_forces[cols].to_numpy()
    save_results(folder, ViewerResults(time=results.coordinates.index.to_numpy(), q=results.q,
                                       element_names=tuple(results.muscle_forces.columns),
                                       activations=np.clip(results.activations.to_numpy(), 0.0, 1.0),
                                       ground_reactions=grf, contact_forces=contact,
                                       body_weight=results.summary["inputs"]["mass_kg"] * G))


def _cycle_axis(results, side):
    cycles = results.summary["trial"]["cycles"][side]
    time = results.coordinates.index.to_numpy()
    for c in cycles:
        if c["start_s"] >= time[0] - 1e-9 and c["end_s"] <= time[-1] + 1e-9:
            return c, (time - c["start_s"]) / (c["end_s"] - c["start_s"]) * 100
    return None, (time - time[0]) / (time[-1] - time[0]) * 100


def _plots(results, folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    time = results.coordinates.index.to_numpy()
    # joint angles and moments over the gait cycle
    rows = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle")
    fig, axes = plt.subplots(2, len(rows), figsize=(3.2 * len(rows), 5.8))
    for s, style in (("r", "C3"), ("l", "C0")):
        cycle, pct = _cycle_axis(results, s)
        mask = (pct >= 0) & (pct <= 100) if cycle else np.ones_like(pct, bool)
        for i, row in enumerate(rows):
            axes[0, i].plot(pct[mask], results.coordinates[f"{row}_{s}"].to_numpy()[mask], style, label=f"{s}")
            axes[1, i].plot(pct[mask], results.moments[f"{row}_{s}_moment"].to_numpy()[mask], style)
            axes[0, i].set_title(row.replace("_", " "), fontsize=9)
    for ax in axes.flat:
        ax.tick_params(labelsize=7)
        ax.axhline(0, color="0.85", lw=0.8)
    axes[1, 0].set_ylabel("moment (N·m)")
    axes[0, 0].set_ylabel("angle (deg)")
    for ax in axes[1]:
        ax.set_xlabel("% gait cycle (own side)", fontsize=8)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "angles_moments.png", dpi=110)
    plt.close(fig)
    # contact forces with Bergmann 2001
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, joint in zip(axes, ("hip", "knee")):
        for s, style in (("r", "C3"), ("l", "C0")):
            cycle, pct = _cycle_axis(results, s)
            mask = (pct >= 0) & (pct <= 100) if cycle else np.ones_like(pct, bool)
            ax.plot(pct[mask], results.contact_forces[f"{joint}_{s}_bw"].to_numpy()[mask], style, label=f"{joint} {s}")
        if joint == "hip":
            ax.axhline(BERGMANN_2001_PEAK_BW, color="k", ls="--", lw=1)
            ax.text(2, BERGMANN_2001_PEAK_BW + 8, "Bergmann et al. 2001: 238 %BW peak (~4 km/h)", fontsize=8)
        ax.set_xlabel("% gait cycle (own side)")
        ax.set_ylabel("contact force (% body weight)")
        ax.set_title(f"{joint} contact force", fontsize=10)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "contact_forces.png", dpi=110)
    plt.close(fig)
    # heat map of muscle forces (per part, right and left)
    forces = results.muscle_forces
    fig, ax = plt.subplots(figsize=(10, 9))
    image = ax.imshow(forces.to_numpy().T, aspect="auto", cmap="magma", interpolation="nearest",
                      extent=[time[0], time[-1], forces.shape[1], 0])
    ticks = np.arange(0, forces.shape[1], 8)
    ax.set_yticks(ticks + 0.5)
    ax.set_yticklabels([forces.columns[i] for i in ticks], fontsize=5)
    ax.set_xlabel("time (s)")
    fig.colorbar(image, ax=ax, label="element force (N)")
    ax.set_title("muscle element forces", fontsize=10)
    fig.tight_layout()
    fig.savefig(folder / "muscle_forces.png", dpi=110)
    plt.close(fig)
