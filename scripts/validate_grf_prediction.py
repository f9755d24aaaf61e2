"""docs/validation/grf_prediction.md: ground reactions predicted from the motion against the plates (issue 32).

Every trial with plates: OpenSim's subject01 walk (bundled), the c3d.org IST trial (``../shared/data/gait/
c3dorg-ist-emg``, if present) and the c3d.org sample 03 walk (bundled, 64 kg: its Plug-in Gait normalisation,
``scripts/c3dorg_sample03_mass.py``). Each is prepared once (scaling, inverse kinematics, inverse dynamics) and its
load sharing solved three ways (:func:`tlem.pipeline.gait.solve_muscles`): ``plates`` (the measured reactions),
``predict`` (contact actuators under both feet in every frame, the plates ignored) and ``auto`` (the plates where
they carry a foot, the contacts elsewhere: ``tlem run``'s default).

The prediction is judged only on frames where the plates measure both feet (neither foot standing on ground no
plate measures, :func:`tlem.stages.ground_prediction.unmeasured_stance`), per measured stance (vertical force above
20 N for at least 5 frames; "complete" when it does not touch the window's ends): r and RMS difference (%BW) of the
vertical, anteroposterior (world x) and mediolateral (world z) force, the centre of pressure's horizontal RMS
distance (cm) in single stance (the other foot unloaded, this one above 20 N on both), the joint moments' RMS
difference (N·m/kg) and the hip and knee contact-force peaks in the stance (%BW), predicted-run against
plate-driven run. Nothing here was used to choose the contact points or thresholds (docs/decisions.md).

A Newton check per trial says how far any prediction from the motion can follow the plates: in single stance on a
plate, the plate's force against ``m (a_com - g)`` from the motion (the centre of mass's acceleration of the
inverse dynamics' q, v, a): a prediction's total force is that by construction, so where the plates disagree with
it, no split between the feet can agree with them.

    .venv/bin/python scripts/validate.py grf_prediction   (or scripts/validate_grf_prediction.py [--out DIR])
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull

from tlem.model.foot_contact import floor_motion, foot_contact_points
from tlem.pipeline.gait import solve_muscles
from tlem.pipeline.motion import prepare_motion
from tlem.pipeline.settings import RunSettings
from tlem.stages import ground_prediction
from tlem.stages.ground_prediction import MEASURED_N, unmeasured_stance

sys.path.insert(0, str(Path(__file__).resolve().parent))
from validation_page import ROOT, page_arguments  # noqa: E402

EXAMPLES = Path(str(resources.files("tlem") / "data" / "examples"))
G = 9.81
MOMENTS = ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle")
SIDE = {"r": "right", "l": "left"}
#: issue 32's "done when" (subject01, plates ignored).
TARGETS = {
    "vertical_r": 0.95,
    "vertical_rms": 10.0,
    "anteroposterior_r": 0.9,
    "mediolateral_r": 0.75,
    "cop_cm": 3.0,
    "peak_bw": 10.0,
}


def trials(shared: Path):
    s01 = EXAMPLES / "opensim-subject01"
    yield (
        "subject01",
        "OpenSim's example walk (72.6 kg, 1.80 m; bundled)",
        dict(trial_path=s01 / "subject01_walk1.trc", static=s01 / "subject01_static.trc", mass=72.6, height=1.80),
    )
    ist = shared / "data" / "gait" / "c3dorg-ist-emg"
    if (ist / "gait-emg.c3d").is_file():
        yield (
            "IST",
            "c3d.org IST trial with EMG (62.6 kg)",
            dict(trial_path=ist / "gait-emg.c3d", static=ist / "static.c3d", mass=62.6),
        )
    yield (
        "c3d.org sample 03",
        "c3d.org sample 03, Plug-in Gait (64 kg; bundled)",
        dict(trial_path=EXAMPLES / "c3dorg-sample03" / "gait-pig.c3d", mass=64.0),
    )


def runs_of(mask):
    d = np.diff(np.concatenate([[0], np.asarray(mask, int), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=False))


def _r(a, b):
    return float(np.corrcoef(a, b)[0, 1]) if a.size > 2 and np.std(a) > 0 and np.std(b) > 0 else float("nan")


def stance_rows(motion, plates, predicted, judged, weak):
    """Per measured stance the comparison of the predict run with the plate-driven run (module docstring)."""
    time, weight = motion.time, motion.mass * G
    meas = {gr.side: gr for gr in plates.ground_reactions}
    pred = {gr.side: gr for gr in predicted.ground_reactions}
    rows = []
    for side, gr in meas.items():
        other = meas.get("l" if side == "r" else "r")
        loaded = np.nan_to_num(gr.force[:, 1]) > MEASURED_N
        for a, b in runs_of(loaded):
            if b - a < 5:
                continue
            k = np.arange(a, b)[judged[a:b]]
            if k.size < 5:
                continue
            row = {
                "side": side,
                "start": time[a],
                "end": time[b - 1],
                "frames": int(k.size),
                "complete": bool(a > 0 and b < time.size),
            }
            for axis, label in ((1, "vertical"), (0, "anteroposterior"), (2, "mediolateral")):
                m_, p_ = gr.force[k, axis], pred[side].force[k, axis]
                row[f"{label}_r"] = _r(m_, p_)
                row[f"{label}_rms"] = float(np.sqrt(np.mean((m_ - p_) ** 2)) / weight * 100)
            single = k[
                (np.nan_to_num(other.force[k, 1]) <= MEASURED_N if other is not None else True)
                & (np.nan_to_num(pred[side].force[k, 1]) > MEASURED_N)
            ]
            d = gr.cop[single][:, [0, 2]] - pred[side].cop[single][:, [0, 2]]
            d = d[np.isfinite(d).all(axis=1)]
            row["cop_cm"] = float(np.sqrt(np.mean(np.sum(d**2, axis=1))) * 100) if len(d) else float("nan")
            row["single_frames"] = int(len(d))
            mass = motion.mass
            diffs = [
                plates.moments[f"{c}_{side}_moment"].to_numpy()[k]
                - predicted.moments[f"{c}_{side}_moment"].to_numpy()[k]
                for c in MOMENTS
            ]
            row["moment_rms"] = {c: float(np.sqrt(np.mean(x**2)) / mass) for c, x in zip(MOMENTS, diffs, strict=False)}
            for joint in ("hip", "knee"):
                col = f"{joint}_{side}_bw"
                row[f"{joint}_peak"] = (
                    float(plates.contact_forces[col].to_numpy()[a:b].max()),
                    float(predicted.contact_forces[col].to_numpy()[a:b].max()),
                    float(weak.contact_forces[col].to_numpy()[a:b].max()),
                )
            rows.append(row)
    return sorted(rows, key=lambda r: (r["start"], r["side"]))


def evaluate(kwargs):
    motion = prepare_motion(**kwargs, ground="auto")
    unmeasured = unmeasured_stance(motion)
    judged = ~(unmeasured["r"] | unmeasured["l"])
    results = {mode: solve_muscles(motion, ground=mode) for mode in ("plates", "predict", "auto")}
    ground_prediction.WEAK_RESIDUALS = True  # the variant: AnyBody's weak pelvis residuals at tlem's cost
    try:
        results["predict_weak"] = solve_muscles(motion, ground="predict")
    finally:
        ground_prediction.WEAK_RESIDUALS = False
    return motion, unmeasured, judged, results


def newton_check(motion, unmeasured):
    """Single stance on a plate (one foot above 20 N, neither standing off the plates): per axis r and RMS (%BW)
    of the plates' total force against m (a_com - g) from the motion."""
    pm, idr = motion.model.pin_model, motion.dynamics
    data = pm.createData()
    total_mass = pin.computeTotalMass(pm)
    acc = []
    for q, v, a in zip(idr.q, idr.v, idr.a, strict=False):
        pin.centerOfMass(pm, data, q, v, a)
        acc.append(data.acom[0].copy())
    needed = total_mass * (np.array(acc) - pm.gravity.linear)
    loaded = [np.nan_to_num(gr.force[:, 1]) > MEASURED_N for gr in motion.reactions]
    single = (sum(x.astype(int) for x in loaded) == 1) & ~(unmeasured["r"] | unmeasured["l"])
    total = sum(gr.force for gr in motion.reactions)
    weight = motion.mass * G
    out = {"frames": int(single.sum())}
    for axis, label in ((1, "vertical"), (0, "anteroposterior"), (2, "mediolateral")):
        m_, p_ = total[single, axis], needed[single, axis]
        out[label] = (_r(m_, p_), float(np.sqrt(np.mean((m_ - p_) ** 2)) / weight * 100) if m_.size else float("nan"))
    return out


# The arms as point masses (arm swing check): Dumas, Cheze & Verriest 2007, J Biomech 40:543-553, Table 2 (men): mass
# fractions of the upper arm 2.4 %, forearm 1.7 %, hand 0.6 % of body mass; centres of mass 45 % and 42 % of the
# segment from the shoulder and the elbow. Approximations of this check (not of a model): the shoulder centre 5 cm
# below the acromion marker along the trunk, the hand's centre 6 cm beyond the wrist's (the page prints the
# result's sensitivity to the segments' centres of mass: arm_swing_words).
ARM_SEGMENTS = ((0.024, 0.45), (0.017, 0.42), (0.006, None))
ARM_MARKERS = {
    "r": ("R.Acromium", "R.Elbow", "R.Wrist.Med", "R.Wrist.Lat"),
    "l": ("L.Acromium", "L.Elbow", "L.Wrist.Med", "L.Wrist.Lat"),
}  # OpenSim's subject01 names
HAT_JOINT = "lumbar_rotation"  # the joint whose child body is the head-arms-trunk


def arm_swing_wrench(motion, centres=(0.45, 0.42)):
    """(n, 3) force N and (n, 3) moment N·m about the world origin: what the arms' own swing, measured by their
    markers, adds to the wrench the motion asks of the ground, beyond the rigid head-arms-trunk's arms (each arm
    segment a point mass fixed in the trunk at its mean place there). None without the arm markers."""
    markers, pm, idr = motion.trial.markers, motion.model.pin_model, motion.dynamics
    names = list(markers.names)
    if any(n not in names for side in ARM_MARKERS.values() for n in side) or markers.time.size != motion.time.size:
        return None
    at = {n: markers.positions[:, names.index(n)] for side in ARM_MARKERS.values() for n in side}
    mass, dt, g = motion.mass, 1.0 / markers.rate, pm.gravity.linear
    data, hat = pm.createData(), []
    for q in idr.q:
        pin.forwardKinematics(pm, data, q)
        hat.append(data.oMi[pm.getJointId(HAT_JOINT)].copy())
    force, moment = np.zeros((len(hat), 3)), np.zeros((len(hat), 3))
    for acromion, elbow, medial, lateral in ARM_MARKERS.values():
        up = np.array([h.rotation[:, 1] for h in hat])  # the trunk's long axis
        shoulder, el, wrist = at[acromion] - 0.05 * up, at[elbow], 0.5 * (at[medial] + at[lateral])
        fore = wrist - el
        hand = wrist + 0.06 * fore / np.linalg.norm(fore, axis=1, keepdims=True)
        centres_ = (shoulder + centres[0] * (el - shoulder), el + centres[1] * fore, hand)
        for (share, _), p in zip(ARM_SEGMENTS, centres_, strict=True):
            local = np.mean([h.actInv(x) for h, x in zip(hat, p, strict=True)], axis=0)
            rigid = np.array([h.act(local) for h in hat])
            a_p, a_r = (np.gradient(np.gradient(x, dt, axis=0), dt, axis=0) for x in (p, rigid))
            force += share * mass * (a_p - a_r)
            moment += share * mass * (np.cross(p, a_p - g) - np.cross(rigid, a_r - g))
    return force, moment


def motion_cop_check(motion, unmeasured, extra=None):
    """Single stance on a plate: the centre of pressure the motion asks for (the wrench its pelvis equations need
    from outside, RNEA without external loads, on the floor found from the motion) and the plates', against the
    outline (convex hull, floor plane) of the stance foot's contact points with strength. Returns (frames, frames
    the motion's lies outside, its largest distance outside cm, the plates' largest, cm; negative: inside; per side
    ("r", "l") the RMS distance, cm, between the motion's centre of pressure and the plates'). In single stance a
    prediction's wrench is the motion's up to the pelvis reserves, so its centre of pressure can come no closer to
    the plates' than the motion's own does, except where the contact points' outline clips it. ``extra``: (force,
    moment) per frame added to the motion's wrench (:func:`arm_swing_wrench`)."""
    pm, idr = motion.model.pin_model, motion.dynamics
    data = pm.createData()
    floor_y, belt = floor_motion(motion.model, idr.q, idr.v)
    points = foot_contact_points(motion.model, floor_y, floor_velocity=belt)
    side_of = np.array([nm.rsplit("_", 1)[1] for nm in points.names])
    loads = {gr.side: np.nan_to_num(gr.force[:, 1]) for gr in motion.reactions}
    off = unmeasured["r"] | unmeasured["l"]
    motion_d, plates_d = [], []
    apart = {"r": [], "l": []}  # the motion's centre of pressure minus the plates', m (x, z)
    for gr in motion.reactions:
        other = loads.get("l" if gr.side == "r" else "r", np.zeros(len(off)))
        for k in np.nonzero((loads[gr.side] > 100.0) & (other < MEASURED_N) & ~off)[0]:
            fr = points.frame(data, idr.q[k], idr.v[k])
            active = (side_of == gr.side) & (fr.factors > 0)
            if active.sum() < 3:
                continue
            hull = ConvexHull(fr.positions[active][:, [0, 2]])
            tau = pin.rnea(pm, data, idr.q[k], idr.v[k], idr.a[k])
            root = data.oMi[1]
            force = root.rotation @ tau[:3]
            moment = root.rotation @ tau[3:6] + np.cross(root.translation, force)  # about the world origin
            if extra is not None:
                force, moment = force + extra[0][k], moment + extra[1][k]
            cop = np.array([(moment[2] + floor_y * force[0]) / force[1], (floor_y * force[2] - moment[0]) / force[1]])
            motion_d.append(float(np.max(hull.equations[:, :2] @ cop + hull.equations[:, 2])) * 100)
            plates_d.append(float(np.max(hull.equations[:, :2] @ gr.cop[k, [0, 2]] + hull.equations[:, 2])) * 100)
            apart[gr.side].append(cop - gr.cop[k, [0, 2]])
    rms = {
        s: float(np.sqrt(np.mean(np.sum(np.square(d), axis=1))) * 100) if d else float("nan") for s, d in apart.items()
    }
    if not motion_d:
        return 0, 0, float("nan"), float("nan"), rms
    return len(motion_d), int(np.sum(np.array(motion_d) > 0)), max(motion_d), max(plates_d), rms


def cycle_words(auto, plates) -> str:
    """Which of the trial's complete gait cycles (its events) each run judges: the auto run's peaks per cycle count
    a stance the plates or the contacts carried; a cycle over frames a segment lacks markers in counts in neither."""

    def judged(run, side):
        return sum(bool(c.get("stance_on_plates")) for c in run.summary["trial"]["cycles"].get(side, []))

    parts = []
    for side, name in (("r", "right"), ("l", "left")):
        cycles = auto.summary["trial"]["cycles"].get(side, [])
        spans = ", ".join(
            f"{c['start_s']:.2f}–{c['end_s']:.2f} s{'' if c.get('stance_on_plates') else ' (not judged)'}"
            for c in cycles
        )
        parts.append(f"{name} {spans or 'none'}: {judged(auto, side)} judged (plates alone: {judged(plates, side)})")
    return (
        "Complete cycles (the trial's events): "
        + "; ".join(parts)
        + ". A cycle is not judged when its stance has no reactions in some frames or a segment lacks markers in it."
    )


def arm_swing_words(motion, unmeasured, apart) -> str:
    """The motion's centre of pressure again with the arms' swing from their markers (:func:`arm_swing_wrench`): how
    much of its distance from the plates' the rigid head-arms-trunk explains; empty without arm markers."""
    runs = {c: arm_swing_wrench(motion, c) for c in ((0.45, 0.42), (0.35, 0.32), (0.55, 0.52))}
    if runs[(0.45, 0.42)] is None:
        return ""
    rms = {c: motion_cop_check(motion, unmeasured, w)[4] for c, w in runs.items()}
    spread = max(abs(rms[c][s] - rms[(0.45, 0.42)][s]) for c in rms for s in "rl")
    return (
        f" With the arms' swing measured by their markers instead of arms fixed in the head-arms-trunk (each arm "
        f"segment a point mass, Dumas et al. 2007's masses; `arm_swing_wrench`): right {_f(rms[(0.45, 0.42)]['r'], 2)}, "
        f"left {_f(rms[(0.45, 0.42)]['l'], 2)} cm (rigid: {_f(apart['r'], 2)}, {_f(apart['l'], 2)}; the segments' "
        f"centres of mass 10 % of their length nearer or farther change these by at most {spread:.2f} cm): the rigid "
        "trunk's arms are not what keeps the motion's centre of pressure from the plates'."
    )


def _f(x, digits=2):
    return "–" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def trial_section(name, about, motion, unmeasured, judged, results):
    plates, predicted, auto = results["plates"], results["predict"], results["auto"]
    rows = stance_rows(motion, plates, predicted, judged, results["predict_weak"])
    n = motion.time.size
    g = predicted.summary["ground_reactions"]
    ga = auto.summary["ground_reactions"]
    gw = results["predict_weak"].summary["ground_reactions"]
    lines = [
        f"## {name}",
        "",
        f"{about}; {n} frames ({motion.time[0]:.2f}–{motion.time[-1]:.2f} s). A foot stands "
        f"off the plates in {int(unmeasured['r'].sum())} (right) and {int(unmeasured['l'].sum())} (left) frames; "
        f"judged: the {int(judged.sum())} frames where the plates measure both feet. Floor from the motion at "
        f"y = {g['floor_y_m'] * 100:.1f} cm; largest pelvis reserve the prediction needs "
        f"{g['pelvis_reserve_max']['force_N']:.0f} N, "
        f"{g['pelvis_reserve_max']['moment_Nm']:.0f} N·m (with the weak residuals variant: "
        f"{gw['pelvis_reserve_max']['force_N']:.0f} N, {gw['pelvis_reserve_max']['moment_Nm']:.0f} N·m).",
        "",
    ]
    if ga.get("grf") == "auto" and ga["source"].startswith("measured (plates) where"):
        counts = {s: sum(v) for s, v in ga["predicted_frames"].items()}

        def off_plate(run):  # the pelvis residual's and the frames-off-the-plates warnings
            return [w for w in run.summary["warnings"] if "pelvis residual" in w or "plates do not measure" in w]

        left = "; ".join(f"“{w.split(':')[0]}”" for w in off_plate(auto))
        lines += [
            f"`--grf auto` (the default) predicts the right foot in {counts['r']} and the left in "
            f"{counts['l']} of {n} frames (the contact episodes off the plates) and keeps the plates "
            f"elsewhere; its warnings: {len(auto.summary['warnings'])} (plates alone: "
            f"{len(plates.summary['warnings'])}); pelvis residual or off-plate warnings: {len(off_plate(auto))} "
            f"(plates alone: {len(off_plate(plates))}){': ' + left if left else ''}. {cycle_words(auto, plates)}",
            "",
        ]
    else:
        lines += ["`--grf auto` keeps the plates: they carry every stance of the window.", ""]
    nc = newton_check(motion, unmeasured)
    lines += [
        f"Newton check (single stance on a plate, {nc['frames']} frames): the plates' force against "
        f"m (a_com − g) from the motion: "
        + "; ".join(
            f"{k} r {_f(nc[k][0])}, RMS {_f(nc[k][1], 1)} %BW" for k in ("vertical", "anteroposterior", "mediolateral")
        )
        + ". A prediction's total force is m (a_com − g) up to the pelvis reserves: where the plates disagree "
        "with it, no split between the feet can follow them.",
        "",
    ]
    n_cop, outside, worst, plates_worst, apart = motion_cop_check(motion, unmeasured)
    lines += [
        f"The motion's centre of pressure (single stance on a plate, {n_cop} frames): outside the stance foot's "
        f"contact points in {outside} frames, up to {_f(worst, 1)} cm (the plates' at most {_f(plates_worst, 1)} cm; "
        "negative: inside). Where it is outside, the pelvis needs a reserve. Its RMS distance from the plates' "
        f"centre of pressure: right {_f(apart['r'], 1)}, left {_f(apart['l'], 1)} cm; in single stance a "
        "prediction's wrench is the motion's up to the pelvis reserves, so its centre of pressure comes no closer "
        "to the plates' than this, except where the contact points' outline clips the motion's."
        + arm_swing_words(motion, unmeasured, apart),
        "",
        "Predicted (plates ignored) against measured, per measured stance, judged frames:",
        "",
        "| stance | frames | vertical r | RMS %BW | AP r | RMS %BW | ML r | RMS %BW | CoP cm (single stance, frames) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {SIDE[r['side']]} {r['start']:.2f}–{r['end']:.2f} s{'' if r['complete'] else ' (edge)'} | "
            f"{r['frames']} | {_f(r['vertical_r'])} | {_f(r['vertical_rms'], 1)} | "
            f"{_f(r['anteroposterior_r'])} | {_f(r['anteroposterior_rms'], 1)} | {_f(r['mediolateral_r'])} | "
            f"{_f(r['mediolateral_rms'], 1)} | {_f(r['cop_cm'], 1)} ({r['single_frames']}) |"
        )
    lines += [
        "",
        "Joint moments (RMS difference, N·m/kg, judged frames of the stance) and stance peaks of the "
        "contact forces (%BW, plate-driven → predicted):",
        "",
        "| stance | " + " | ".join(MOMENTS) + " | hip peak | knee peak | with weak residuals: hip, knee |",
        "|---|" + "---|" * (len(MOMENTS) + 3),
    ]
    for r in rows:
        hp, kp = r["hip_peak"], r["knee_peak"]
        lines.append(
            f"| {SIDE[r['side']]} {r['start']:.2f}–{r['end']:.2f} s{'' if r['complete'] else ' (edge)'} | "
            + " | ".join(f"{r['moment_rms'][c]:.2f}" for c in MOMENTS)
            + f" | {hp[0]:.0f} → {hp[1]:.0f} ({hp[1] - hp[0]:+.0f}) | {kp[0]:.0f} → {kp[1]:.0f} "
            f"({kp[1] - kp[0]:+.0f}) | {hp[2]:.0f}, {kp[2]:.0f} |"
        )
    return lines, rows


#: The variants measured on subject01 (label, run settings): the force cut-off the predicted reactions are filtered
#: at (the default the plates' 6 Hz; None: unfiltered, the method before) and IDO bounds (no activation dynamics).
VARIANTS = (
    ("unfiltered (the method before)", dict(force_cutoff_hz=None)),
    ("4 Hz", dict(force_cutoff_hz=4.0)),
    ("6 Hz (default: the plates' cut-off)", dict()),
    ("10 Hz", dict(force_cutoff_hz=10.0)),
    ("unfiltered, IDO bounds", dict(force_cutoff_hz=None, bounds="ido")),
    ("6 Hz, IDO bounds", dict(bounds="ido")),
)
LEG_MOMENTS = [f"{c}_{s}_moment" for s in "rl" for c in ("hip_flexion", "hip_adduction", "knee_angle", "ankle_angle")]


def largest_jumps(motion, result):
    """The largest change from one frame to the next of the legs' joint moments (N·m) and of a foot's vertical
    force (%BW)."""
    moments = np.abs(np.diff(result.moments[LEG_MOMENTS].to_numpy(), axis=0)).max()
    weight = motion.mass * G
    force = max(np.abs(np.diff(gr.force[:, 1])).max() for gr in result.ground_reactions) / weight * 100
    return float(moments), float(force)


def sensitivity_section(motion, judged, results):
    """subject01: the page's figures under each variant (:data:`VARIANTS`), with the plate-driven run's beside."""
    plates = results["plates"]
    lines = [
        "## Sensitivity (subject01): the filter and the activation dynamics",
        "",
        "Each row a `--grf predict` run; complete stances (right 0.63–1.40 s, left 1.25–2.02 s): the force r, the "
        "centre of pressure's RMS distance in single stance, the stance peaks' difference from the plate-driven run "
        "(IFDO, %BW), the frames with a leg reserve above 1 N·m and the largest change from one frame to the next of "
        "a leg's joint moment and of a foot's vertical force. None of these was chosen by this table: the default "
        "cut-off is the one the plates are filtered at.",
        "",
        "| variant | vertical r | AP r | ML r | CoP cm | hip peak Δ | knee peak Δ | leg-reserve frames | "
        "largest jump N·m, %BW |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    p_jump = largest_jumps(motion, plates)
    p_res = int((plates.reserves.abs() > 1).any(axis=1).sum())
    lines.append(f"| plates (plate-driven run) | – | – | – | – | – | – | {p_res} | {p_jump[0]:.0f}, {p_jump[1]:.0f} |")
    for label, kw in VARIANTS:
        run = solve_muscles(motion, ground="predict", settings=RunSettings(**kw))
        rows = [r for r in stance_rows(motion, plates, run, judged, run) if r["complete"]]
        jump = largest_jumps(motion, run)

        def both(key, digits=2, rows=rows):
            return " / ".join(_f(r[key], digits) for r in rows)

        def peaks(joint, rows=rows):
            return " / ".join(f"{r[f'{joint}_peak'][1] - r[f'{joint}_peak'][0]:+.0f}" for r in rows)

        reserves = int((run.reserves.abs() > 1).any(axis=1).sum())
        lines.append(
            f"| {label} | {both('vertical_r')} | {both('anteroposterior_r')} | {both('mediolateral_r')} | "
            f"{both('cop_cm', 1)} | {peaks('hip')} | {peaks('knee')} | {reserves} | {jump[0]:.0f}, {jump[1]:.0f} |"
        )
    return lines + [""]


def verdict(rows, motion_cop_rms=None):
    """issue 32's targets on the complete stances of subject01; ``motion_cop_rms``: per side the RMS distance (cm)
    of the motion's own centre of pressure from the plates' in single stance (:func:`motion_cop_check`), said beside
    the centre of pressure's target."""
    done = [r for r in rows if r["complete"]]
    checks = [
        ("vertical r ≥ 0.95", all(r["vertical_r"] >= TARGETS["vertical_r"] for r in done)),
        ("vertical RMS ≤ 10 %BW", all(r["vertical_rms"] <= TARGETS["vertical_rms"] for r in done)),
        ("anteroposterior r ≥ 0.9", all(r["anteroposterior_r"] >= TARGETS["anteroposterior_r"] for r in done)),
        ("mediolateral r ≥ 0.75", all(r["mediolateral_r"] >= TARGETS["mediolateral_r"] for r in done)),
        ("centre of pressure ≤ 3 cm RMS in single stance", all(r["cop_cm"] <= TARGETS["cop_cm"] for r in done)),
        (
            "hip and knee stance peaks within 10 %BW of the plate-driven run",
            all(
                abs(r[f"{j}_peak"][1] - r[f"{j}_peak"][0]) <= TARGETS["peak_bw"] for r in done for j in ("hip", "knee")
            ),
        ),
    ]
    lines = [f"- {'met' if ok else '**not met**'}: {text}" for text, ok in checks]
    if motion_cop_rms:
        lines[4] += (
            f" (the motion's own centre of pressure is {_f(motion_cop_rms['r'], 1)} / {_f(motion_cop_rms['l'], 1)} cm "
            "RMS from the plates' in single stance, right / left: where the motion fixes the stance foot's wrench, "
            "no contact model can follow the plates' closer than the foot's outline clips it; below)"
        )
    return lines


HEADER = """# Ground reactions predicted from the motion (issue 32)

Generated by `scripts/validate_grf_prediction.py` (also `scripts/validate.py`); do not edit by hand.

**Method** (`muscles/contact.py`, `tlem/model/foot_contact.py`, `tlem/stages/ground_prediction.py`;
docs/decisions.md): AnyBody's (Fluit et al. 2014, J Biomech 47:2321). 23 contact nodes under each foot after
AnyBody's `CreateFootContactNodes25` (the `AnyBody/GRF-prediction` repository, commit 0ab8290) on the TLEM 2.0
foot, projected on its plantar plane; each node a normal push and four friction-cone edges (mu 0.5), strength
200 N, full below 3.2 cm and 0.12 m/s, none above 4 cm or 0.8 m/s (AnyBody's `FootPlateConditionalContact.any`
defaults); solved with the muscles in the load sharing's per-frame QP, the pelvis's six equations balanced by
the contacts and, where nothing else can, by reserves at the load sharing's exact penalty (AnyBody's intent for its
weak residuals, `WeakResiduals.any`; those themselves, strength 10 at tlem's cost, are measured as a variant:
`tlem.stages.ground_prediction.WEAK_RESIDUALS`). The floor's height and surface velocity come from the motion. Each
foot's predicted wrench is then filtered as the plates' are (zero-lag Butterworth at the force cut-off, 6 Hz; centre
of pressure and free moment recomputed, none applied below 20 N), and the muscles share the joint moments of those
reactions as they share the plates' (`tlem.stages.ground_prediction.band_limited`). None of these was chosen by
looking at plates or contact forces.

**Published figures.** Fluit et al. 2014 validated the method on nine subjects' activities of daily living
against plates and found no significant difference between predicted and measured mean ground reactions except
the transverse moment (their abstract); their per-component correlations and errors are not quoted here because
the paper's text was not available when this page was written. Issue 32's targets (below) stand in for them.

**Reading the figures.** The vertical and anteroposterior forces follow the plates on subject01, whose plates agree
with its motion (the Newton check). On IST and sample 03 the plates and the motion disagree in single stance (the
Newton check's mediolateral r is negative on both, sample 03's vertical r near zero): there no prediction from the
motion can follow the plates, and the per-stance figures say more about the data than about the contacts.

**Why the hip and knee peaks rose, and what changed** (the sensitivity table below). Solved frame by frame, the
contacts' split between the feet and along each foot is chosen afresh in every frame: in double support and where a
foot's contacts turn on or off (heel strike, toe-off; where the pelvis needs a reserve its exact penalty loads
whatever contact has strength left) the predicted reactions jumped from one 17 ms frame to the next several times
as much as the plates' (the table's last column). IFDO's activation bounds
cannot follow such jumps: muscles activated for one frame's split stay active in the next (reserves, co-contraction),
and the stance peaks rose by +150…+260 %BW; with IDO bounds (no activation dynamics) the same unfiltered reactions
gave peaks far closer to the plate-driven run's. The motion the reactions balance is filtered at 6 Hz, and measured
forces are filtered at the kinematics' cut-off for the same reason (Kristianslund et al. 2012, J Biomech 45:666;
the thesis filters markers and forces alike, ch. 5.2.3): the predicted reactions now go through the plates' filter.
What is left: in single stance the motion fixes the stance foot's whole wrench, so there the prediction follows the
model's dynamics, not the plates'; the motion's centre of pressure leaves the foot's contact points (mostly
mediolaterally, each trial's section says how often and how far) where the plates' stays inside: there the pelvis
needs its reserve, and no contact model can change that. AnyBody's weak residuals at tlem's cost (the last column) carry more than the pelvis needs
(their peak above the reserves') and bring the peaks below the plate-driven run's; they stay a variant, not chosen
by this comparison (docs/decisions.md).
"""


def main(argv=None) -> int:
    def options(p):
        p.add_argument("--shared", type=Path, default=ROOT.parent / "shared")

    args = page_arguments(__doc__, argv, options)
    lines = HEADER.splitlines() + [""]
    sections = []
    subject01_rows, subject01_cop = [], None
    for name, about, kwargs in trials(args.shared):
        print(f"{name} ...", flush=True)
        motion, unmeasured, judged, results = evaluate(kwargs)
        text, rows = trial_section(name, about, motion, unmeasured, judged, results)
        sections += text + [""]
        if name == "subject01":
            subject01_rows = rows
            subject01_cop = motion_cop_check(motion, unmeasured)[4]
            sections += sensitivity_section(motion, judged, results)
    lines += ["## Issue 32's targets on subject01 (complete stances, plates ignored)", ""] + verdict(
        subject01_rows, subject01_cop
    )
    lines += [""] + sections
    page = args.out / "grf_prediction.md"
    page.write_text("\n".join(lines).rstrip() + "\n")
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    main()
