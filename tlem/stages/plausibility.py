"""Plausibility checks of a gait run: findings (warnings, errors) computed from its data, nothing printed.

Each check compares one quantity of the run with a bound from the literature or from what a walk
is (the thresholds and their sources are in ``docs/plausibility.md``). A *warning* says that a
result is doubtful and why; an *error* says that it cannot mean anything (markers in the wrong
units, plate forces of no human) and the run stops (:func:`raise_errors`).

:func:`ik_findings`, :func:`marker_findings`, :func:`ground_findings` and :func:`residual_findings`
check what the run measured and fitted, before the muscles are solved (:mod:`tlem.pipeline.gait`);
:func:`sharing_findings` and :func:`contact_findings` the load sharing and the joint contact forces.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tlem.errors import TlemError
from tlem.model.defaults import CONTACT_JOINTS  # constants only: the command line words peaks with this module

G = 9.81

# --- inverse kinematics ---------------------------------------------------------------------------
# OpenSim's best practices for inverse kinematics ("Simulation with OpenSim - Best Practices", OpenSim
# documentation): RMS marker error below about 2 cm, maximum below 4 cm. Above 2 cm RMS: a warning.
IK_RMS_WARN_M = 0.02
# A median RMS of 10 cm is beyond any soft-tissue artefact of skin markers (the largest error source,
# up to about 3 cm on the thigh: Leardini et al. 2005, Gait Posture 21:212-225) and five times
# OpenSim's bound: the markers are not those of the model (units, labels, another subject). An error.
IK_RMS_ERROR_M = 0.10

# --- pelvis residuals -----------------------------------------------------------------------------
# OpenSim's guidance for residuals (same page, "Residual Reduction Algorithm"): peak residual forces
# below 10-25 N, peak residual moments below 75 N·m. It is meant for kinematics adjusted by RRA; tlem
# runs no RRA, so the residuals of inverse dynamics of a good trial exceed it (the bundled subject01
# walk: about 190 N) - the warning says so and gives the figures.
RESIDUAL_FORCE_WARN_N = 25.0
RESIDUAL_MOMENT_WARN_NM = 75.0

# --- ground reactions -----------------------------------------------------------------------------
# Walking has no flight phase: a foot is always on the ground, and the vertical ground reaction of
# walking stays above about 0.7 body weight in single support (Winter 2009, Biomechanics and Motor
# Control of Human Movement, 4th ed., ch. 5; the bundled subject01 walk: 0.79 BW at its lowest). Frames
# with less than 0.2 BW on the plates have a foot on ground that the plates do not measure.
UNSUPPORTED_BW = 0.2
# A foot's loading of a plate in walking peaks at 1.0-1.3 body weight (Winter 2009): a peak below 0.5 BW
# on every plate is a wrong body mass or plate units.
LOW_PEAK_BW = 0.5
MARKERS_PER_SEGMENT = 3  # a rigid segment's orientation needs three markers that are not on one line
# The body-mass check: over the frames the plates carry the body (MASS_CHECK_SHARE), the mean total vertical plate
# force in body weights. The body's vertical acceleration averages out over stance phases (1.00 on subject01's 151
# frames, 0.95 on the IST trial, whose walk partly leaves the plates); outside 0.8-1.25 the given mass is off by more
# than a fifth (a 45 kg mass for subject01's 72.6 kg gives 1.61).
MASS_CHECK_BW = (0.8, 1.25)
MASS_CHECK_MIN_FRAMES = 20
MASS_CHECK_SHARE = 0.5  # of the frames' 95th percentile of the total plate force (see ground_findings)
# Running peaks at about 2.5-3 BW (Cavanagh & Lafortune 1980, J Biomech 13:397-406: 2.8 BW at 4.5 m/s):
# more than 3 BW is no walk.
HIGH_PEAK_BW = 3.0
# The largest ground reactions of human movement are those of landings: peak vertical forces up to about 11
# body weight in drop landings from 1.28 m (McNitt-Gray JL 1993, Kinetics of the lower extremities
# during drop landings from three heights, J Biomech 26:1037-1046). Beyond 25 BW, more than twice the
# highest of them, the plate forces are not a person's (units, calibration): an error.
IMPOSSIBLE_PEAK_BW = 25.0

# --- joint contact forces -------------------------------------------------------------------------
# The highest joint contact force measured in vivo: 870 %BW at the hip while stumbling (Bergmann,
# Graichen & Rohlmann 1993, J Biomech 26:969-990; Bergmann et al. 2004, Langenbecks Arch Surg
# 389:53-59: "higher than eight-times the body weight"). Above it: a warning.
CONTACT_WARN_BW = 870.0
# Ten times that is beyond any load a joint carries and any error of a sane input: an error.
CONTACT_ERROR_BW = 8700.0

# the segments whose markers inverse kinematics needs: with neither thigh nor shank markers a leg's
# angles come from the joint limits and the foot alone
LEG_SEGMENTS = {"r": ("femur_r", "tibia_r"), "l": ("femur_l", "tibia_l")}


@dataclass(frozen=True)
class Finding:
    """One result of a check: ``level`` "note" (recorded in summary.json only), "warning" (also printed)
    or "error" (the run stops), ``check`` its name, ``message`` for people."""

    level: str
    check: str
    message: str
    path: object = None  # the file concerned, when it is not the trial (e.g. the ground reaction file)


def _intervals(time: np.ndarray, mask: np.ndarray) -> str:
    """The time intervals where ``mask`` holds, as text ("0.52-0.61 s, 1.20 s")."""
    out, k, n = [], 0, mask.size
    while k < n:
        if mask[k]:
            j = k
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append(f"{time[k]:.2f} s" if j == k else f"{time[k]:.2f}-{time[j]:.2f} s")
            k = j + 1
        else:
            k += 1
    return ", ".join(out[:5]) + (f" and {len(out) - 5} more" if len(out) > 5 else "")


def ik_findings(ik_rms) -> list[Finding]:
    """RMS marker residual of inverse kinematics per frame (m; None: no IK was run)."""
    if ik_rms is None:
        return []
    rms = np.asarray(ik_rms, float)
    if rms.size == 0 or not np.isfinite(rms).any():
        return [Finding("error", "ik_residual", "inverse kinematics fitted no frame (no marker data)")]
    median, worst = float(np.nanmedian(rms)), float(np.nanmax(rms))
    if median > IK_RMS_ERROR_M:
        return [
            Finding(
                "error",
                "ik_residual",
                f"inverse kinematics residual {median:.3g} m RMS (median over frames): far beyond soft-tissue "
                f"artefact (limit {IK_RMS_ERROR_M * 100:.0f} cm); the markers do not fit the model (units "
                f"mislabelled, e.g. metres marked mm? wrong labels?)",
            )
        ]
    if worst > IK_RMS_WARN_M:
        n = int(np.sum(rms > IK_RMS_WARN_M))
        return [
            Finding(
                "warning",
                "ik_residual",
                f"inverse kinematics residual up to {worst * 100:.1f} cm RMS ({n} frames above OpenSim's "
                f"{IK_RMS_WARN_M * 100:.0f} cm guidance)",
            )
        ]
    return []


def marker_findings(time, marker_time, positions, names, bodies: dict) -> list[Finding]:
    """Segments whose markers hold no data in the analysed frames.

    ``positions`` (n, m, 3) of the markers ``names`` at ``marker_time``; ``bodies`` maps each marker
    inverse kinematics uses to its segment.
    """
    if positions is None or not bodies:
        return []
    marker_time = np.asarray(marker_time, float)
    inside = (marker_time >= time[0] - 1e-9) & (marker_time <= time[-1] + 1e-9)
    seen = (
        np.isfinite(np.asarray(positions)[inside]).all(axis=2).any(axis=0)
        if inside.any()
        else np.zeros(len(names), bool)
    )
    segments: dict[str, bool] = {}
    for name, body in bodies.items():
        if name in names:
            segments[body] = segments.get(body, False) or bool(seen[names.index(name)])
        else:
            segments.setdefault(body, False)
    empty = sorted(b for b, s in segments.items() if not s)
    out = []
    for side, legs in LEG_SEGMENTS.items():
        if all(s in empty for s in legs):
            out.append(
                Finding(
                    "error",
                    "segments_without_markers",
                    f"no {' or '.join(legs)} marker has data in {time[0]:.2f}-{time[-1]:.2f} s: the "
                    f"{'right' if side == 'r' else 'left'} leg's angles would be invented",
                )
            )
    if empty and not out:
        out.append(
            Finding(
                "warning",
                "segments_without_markers",
                f"segments with no marker data in {time[0]:.2f}-{time[-1]:.2f} s: {', '.join(empty)}; "
                f"their angles come from the neighbouring segments and the joint limits only",
            )
        )
    # a segment that has three or more markers in most frames but fewer in some: its orientation there rests on
    # fewer markers than it needs (a rigid body takes three), so its angles and everything after them are guesses
    if inside.any():
        present = np.isfinite(np.asarray(positions)[inside]).all(axis=2)  # (frames, markers)
        frames_time = marker_time[inside]
        short = [
            f"{body} ({_intervals(frames_time, few)})"
            for body, few in _segments_losing_markers(present, names, bodies).items()
            if body not in empty
        ]
        # a leg with no thigh or shank marker at all over a stretch of the window: its angles there are made up from
        # the joint limits and the gap filling, and its moments and contact forces with them
        for side, legs in LEG_SEGMENTS.items():
            columns = [names.index(n) for n, b in bodies.items() if b in legs and n in names]
            if not columns or all(s in empty for s in legs):
                continue
            bare = ~present[:, columns].any(axis=1)
            if bare.any():
                out.append(
                    Finding(
                        "warning",
                        "leg_without_markers",
                        f"the {'right' if side == 'r' else 'left'} leg has no {' or '.join(legs)} marker "
                        f"with data in {_intervals(frames_time, bare)} ({100 * bare.mean():.0f} % of the "
                        f"frames): its angles there are invented, and its moments and contact forces "
                        f"there mean nothing (analyse the frames with markers with --time)",
                    )
                )
        if short:
            out.append(
                Finding(
                    "warning",
                    "segments_with_few_markers",
                    f"segments with fewer than {MARKERS_PER_SEGMENT} markers with data in some frames: "
                    f"{'; '.join(short)}; their orientation there is not measured, and the angles, "
                    f"moments and forces there are not to be trusted (a gait cycle over them is not judged)",
                )
            )
    return out


def _segments_losing_markers(present, names, bodies: dict) -> dict:
    """Per segment that has :data:`MARKERS_PER_SEGMENT` markers with data in some frames but not in others, those
    frames (bool over ``present``'s rows); ``present`` (frames, markers) bool, ``bodies`` marker -> segment. (Measured
    in some frames, not in others: a median rule missed segments gone for half the walk.)"""
    out = {}
    for body in sorted(set(bodies.values())):
        columns = [names.index(n) for n, b in bodies.items() if b == body and n in names]
        few = present[:, columns].sum(axis=1) < MARKERS_PER_SEGMENT
        if few.any() and (~few).any():
            out[body] = few
    return out


def poorly_measured(time, marker_time, positions, names, bodies: dict) -> dict:
    """Per side ("r", "l"), the frames (``time``, s) in which the pelvis or a segment of that leg has fewer than
    :data:`MARKERS_PER_SEGMENT` markers with data while it has them in other frames of the window (the rule of
    :func:`marker_findings`' "segments with fewer than 3 markers"): its orientation there is not measured, so a gait
    cycle over those frames is not judged. ``positions`` (n, m, 3) of the markers ``names`` at ``marker_time``;
    ``bodies`` maps each marker inverse kinematics uses to its segment."""
    time = np.asarray(time, float)
    out = {side: np.zeros(time.size, bool) for side in LEG_SEGMENTS}
    if positions is None or not bodies or not time.size:
        return out
    marker_time = np.asarray(marker_time, float)
    inside = (marker_time >= time[0] - 1e-9) & (marker_time <= time[-1] + 1e-9)
    if not inside.any():
        return out
    present = np.isfinite(np.asarray(positions)[inside]).all(axis=2)  # (frames, markers)
    for body, few in _segments_losing_markers(present, names, bodies).items():
        at_time = np.interp(time, marker_time[inside], few.astype(float)) > 0.0  # a frame next to one counts
        for side in out:
            if body == "pelvis" or body.endswith(f"_{side}"):
                out[side] |= at_time
    return out


def ground_findings(time, vertical, mass: float) -> list[Finding]:
    """Ground reactions against the body weight: ``vertical`` (n_feet, n) vertical forces (N, up)."""
    weight = mass * G
    v = np.nan_to_num(np.asarray(vertical, float), nan=0.0)
    total = v.sum(axis=0) / weight
    peak = float(np.max(np.abs(v))) / weight if v.size else 0.0
    if peak > IMPOSSIBLE_PEAK_BW:
        return [
            Finding(
                "error",
                "ground_reaction",
                f"a plate force of {peak:.3g} times body weight ({mass:g} kg): no human movement comes near "
                f"{IMPOSSIBLE_PEAK_BW:g} (plate units or calibration? body mass?)",
            )
        ]
    out = []
    if peak > HIGH_PEAK_BW:
        out.append(
            Finding(
                "warning",
                "ground_reaction",
                f"plate forces up to {peak:.2g} times body weight ({mass:g} kg): more than running "
                f"({HIGH_PEAK_BW:g}); is the body mass right?",
            )
        )
    elif peak < LOW_PEAK_BW:
        out.append(
            Finding(
                "warning",
                "ground_reaction",
                f"plate forces peak at {peak:.2g} times body weight ({mass:g} kg); a foot in walking loads a "
                f"plate with 1.0-1.3 (is the body mass right? plate units?)",
            )
        )
    # the frames the plates carry (nearly) the whole body: at least half their own 95th percentile, whatever mass
    # was given (frames with a foot on unmeasured ground carry less and would bias the mean low)
    level = float(np.percentile(total, 95)) if total.size else 0.0
    carried = total >= MASS_CHECK_SHARE * level if level > 0 else np.zeros(total.size, bool)
    mean = float(total[carried].mean()) if carried.sum() >= MASS_CHECK_MIN_FRAMES else None
    if mean is not None and peak >= LOW_PEAK_BW and not MASS_CHECK_BW[0] <= mean <= MASS_CHECK_BW[1]:
        out.append(
            Finding(
                "warning",
                "body_mass",
                f"the plates carry {mean:.2f} times the body weight of {mass:g} kg on average over the "
                f"{int(carried.sum())} frames they carry the body (walking: about 1, the vertical "
                f"accelerations averaging out): is the body mass right? The plates suggest about "
                f"{mass * mean:.0f} kg",
            )
        )
    low = total < UNSUPPORTED_BW
    if low.any() and peak >= LOW_PEAK_BW:
        out.append(
            Finding(
                "warning",
                "unsupported_frames",
                f"{int(low.sum())} of {low.size} frames with less than {UNSUPPORTED_BW:g} body weight on the "
                f"plates ({_intervals(time, low)}): a foot is on ground the plates do not measure (the walk "
                f"runs off the plates?); joint moments and contact forces there are wrong",
            )
        )
    return out


def residual_findings(residual_force, residual_moment, mass: float, time=None, unmeasured=None) -> list[Finding]:
    """Peak pelvis residual forces (n, 3) N and moments (n, 3) N·m against OpenSim's guidance, judged on the frames
    whose motion is measured: ``unmeasured`` (n,) bool (with ``time``, s) marks those a segment lacks markers in, or
    near one (:func:`tlem.pipeline.motion.unmeasured_frames`); there the residual says how wrong the motion is, not
    whether the ground reactions carry the body, and the finding only names it."""
    f = np.abs(np.asarray(residual_force, float))
    m = np.abs(np.asarray(residual_moment, float))
    if not (np.isfinite(f).all() and np.isfinite(m).all()):
        return [Finding("warning", "pelvis_residuals", "pelvis residuals are not finite in some frames")]
    aside = ""
    if unmeasured is not None and np.any(unmeasured) and not np.all(unmeasured):
        out = np.asarray(unmeasured, bool)
        uf, um = float(f[out].max()), float(m[out].max())
        f, m = f[~out], m[~out]
        if uf > f.max() or um > m.max():
            aside = (
                f"; not judged: up to {uf:.0f} N and {um:.0f} N·m where a segment is not measured or within "
                f"the coordinate filter's period of such a frame ({_intervals(np.asarray(time), out)})"
            )
    pf, pm = float(f.max()), float(m.max())
    parts = []
    if pf > RESIDUAL_FORCE_WARN_N:
        parts.append(f"force {pf:.0f} N ({pf / (mass * G):.2g} body weight; guidance 10-{RESIDUAL_FORCE_WARN_N:g} N)")
    if pm > RESIDUAL_MOMENT_WARN_NM:
        parts.append(f"moment {pm:.0f} N·m (guidance {RESIDUAL_MOMENT_WARN_NM:g} N·m)")
    if not parts:
        return (
            [Finding("note", "pelvis_residuals", f"pelvis residuals within OpenSim's guidance{aside}")] if aside else []
        )
    # Above the post-RRA guidance only: a note (summary.json's "plausibility"), since every trial's
    # inverse dynamics exceeds it without RRA. A residual force above body weight is a warning: the
    # measured ground reactions then leave a whole body weight unexplained (a foot off the plates).
    gross = pf > mass * G
    return [
        Finding(
            "warning" if gross else "note",
            "pelvis_residuals",
            f"peak pelvis residual {' and '.join(parts)}, above OpenSim's guidance for residuals (meant after "
            f"RRA; tlem runs none)"
            + (
                "; larger than body weight: the measured loads do not carry this body "
                "(a foot on ground the plates do not measure, or the body mass)"
                if gross
                else ""
            )
            + aside,
        )
    ]


def sharing_findings(status_counts: dict, frames: int, not_solved: int) -> list[Finding]:
    """Frames the load sharing did not solve (``status_counts``: solver status -> count over components)."""
    if not not_solved:
        return []
    statuses = ", ".join(f"{k} {v}" for k, v in sorted(status_counts.items()) if k != "solved")
    level = "error" if not_solved >= frames else "warning"
    return [
        Finding(
            level,
            "load_sharing",
            f"load sharing not solved in {not_solved} of {frames} frames ({statuses}); their muscle and "
            f"contact forces are not a solution",
        )
    ]


def contact_findings(
    time, contact: dict, mass: float, edges: tuple[float, float, float] | None = None, unmeasured=None
) -> list[Finding]:
    """Joint contact forces (``contact``: name -> (n, 3) N) against the highest loads measured in vivo.

    ``edges``: (first, last, width) s of the recording; a peak within ``width`` of its first or last frame is said
    to lie where the filters' edges make the moments unreliable; one in a frame of ``unmeasured`` ((n,) bool,
    :func:`tlem.pipeline.motion.unmeasured_frames`), where a segment is not measured."""
    weight = mass * G
    out, worst = [], {}
    for name, values in contact.items():
        if name.rsplit("_", 1)[0] not in CONTACT_JOINTS or np.ndim(values) != 2:
            continue
        bw = np.linalg.norm(values, axis=1) / weight * 100
        if np.isfinite(bw).any():
            k = int(np.nanargmax(bw))
            worst[name] = (float(bw[k]), float(time[k]), unmeasured is not None and bool(unmeasured[k]))
    too_high = {k: v for k, v in worst.items() if v[0] > CONTACT_WARN_BW}
    if not too_high:
        return out

    def at_edge(t):
        return edges is not None and (t < edges[0] + edges[2] or t > edges[1] - edges[2])

    text = ", ".join(
        f"{k} {v[0]:.3g} %BW at {v[1]:.2f} s"
        + (" (at the recording's edge, where the filters' edges make the moments unreliable)" if at_edge(v[1]) else "")
        + (" (where a segment is not measured)" if v[2] and not at_edge(v[1]) else "")
        for k, v in sorted(too_high.items())
    )
    if max(v[0] for v in too_high.values()) > CONTACT_ERROR_BW:
        out.append(
            Finding(
                "error",
                "contact_forces",
                f"joint contact forces of no joint: {text} (ten times the highest load measured in vivo, "
                f"{CONTACT_WARN_BW:g} %BW)",
            )
        )
    else:
        out.append(
            Finding(
                "warning",
                "contact_forces",
                f"joint contact forces above the highest measured in vivo ({CONTACT_WARN_BW:g} %BW, hip, "
                f"stumbling): {text} (any frame; the verdict judges the peaks per complete cycle)",
            )
        )
    return out


def raise_errors(findings: list[Finding], path=None) -> None:
    """The first error of ``findings`` as a TlemError naming its file, else ``path`` (the trial); nothing
    if there is none."""
    for f in findings:
        if f.level == "error":
            raise TlemError(f.message, f.path if f.path is not None else path)


def messages(findings: list[Finding]) -> list[str]:
    """The warnings' messages, for ``summary.json``'s ``warnings``."""
    return [f.message for f in findings if f.level == "warning"]


# --- the verdict ---------------------------------------------------------------------------------
# A stance peak above the highest mean walking peak of a joint's instrumented implants plus VERDICT_SD of the
# patients' between-subject SD is called not physiological: hip 247 %BW mean, SD 20 (Bergmann et al. 2016, PLoS ONE
# 11:e0155612, OrthoLoad's 10 patients; tlem.analyses.in_vivo_loads) -> 307 %BW. Three SD: nearly every patient
# (99.7 % of a normal spread) lies below it, with room for subjects younger and faster than the patients. The knee's
# references give no between-patient SD (Kutzner et al. 2010, J Biomech 43:2164-2173: the mean of 5, 261 %BW), so
# the hip's relative spread (SD / mean, 8 %) is taken for it -> 324 %BW.
VERDICT_SD = 3.0
# Reserves in more than this share of the analysed frames of a leg: the muscles carry too little of the moments for
# the contact forces to be the muscles' (issue 28's rule; a reserve is used only where no muscle forces within the
# bounds balance a frame, so a quarter of the frames is more than a whole loading response and push-off together).
VERDICT_RESERVE_SHARE = 0.25
SIDE_NAMES = {"r": "right", "l": "left"}


def verdict_limits() -> dict[str, dict]:
    """Per joint ("hip", "knee"): the stance-peak limit of the verdict (%BW) and how it was made (see
    :data:`VERDICT_SD`), from the references of :mod:`tlem.analyses.in_vivo_loads`."""
    from tlem.analyses.in_vivo_loads import REFERENCE_JOINTS, references  # beside the validation: same layer

    with_sd = [r for j in REFERENCE_JOINTS for r in references(j) if r.sd_bw is not None and r.peak_bw]
    relative = float(np.mean([r.sd_bw / r.peak_bw for r in with_sd]))
    out = {}
    for joint in REFERENCE_JOINTS:
        top = max((r for r in references(joint) if r.peak_bw is not None), key=lambda r: r.peak_bw)
        sd, how = (
            (top.sd_bw, "its between-patient SD")
            if top.sd_bw is not None
            else (
                relative * top.peak_bw,
                f"the hip patients' relative SD ({relative:.1%} of the mean; the knee's sources give none)",
            )
        )
        out[joint] = {
            "limit_bw": float(top.peak_bw + VERDICT_SD * sd),
            "mean_bw": float(top.peak_bw),
            "sd_bw": float(sd),
            "reference": top.label,
            "how": f"{top.label}'s mean walking peak {top.peak_bw:.0f} %BW + {VERDICT_SD:g} x {how} {sd:.0f} %BW",
        }
    return out


#: The one wording of a contact-force peak wherever one is printed (the verdict's ``peak_kind``, the terminal, the
#: scenario lines): the maximum over a complete gait cycle (strike to strike) whose stance the plates measured
#: (tlem.io.trial.cycles_inside), or, in a run that predicted ground reactions (--grf auto, predict), whose stance
#: measured or predicted reactions carried (tlem.pipeline.complete_cycles); any other maximum is labelled as such
CYCLE_PEAKS = "per complete gait cycle on the plates"
CYCLE_PEAKS_PREDICTED = "per complete gait cycle (its stance's ground reactions measured or predicted)"


def predicted_anywhere(ground_reactions: dict) -> bool:
    """Whether a run predicted a foot's ground reaction in any frame (its ``summary["ground_reactions"]``: per side
    a 0/1 per frame, ``predicted_frames``), so that a complete cycle may be one whose stance predicted reactions
    carried."""
    return any(any(v) for v in (ground_reactions.get("predicted_frames") or {}).values())


def verdict(
    peaks: dict,
    frames: int,
    reserve_frames: dict,
    infeasible_frames: dict,
    *,
    residual_force_bw: float,
    unsupported_frames: int,
    peak_kind: dict | None = None,
) -> dict:
    """Whether the run's joint loads are physiological, per leg and joint, and why not.

    ``peaks``: ``"hip_r"`` -> stance peaks (%BW, one per complete cycle on the plates, or per complete stance where
    there is no cycle); ``frames``: the frames analysed; ``reserve_frames`` / ``infeasible_frames``: ``"r"``/``"l"``
    -> frames of that leg with a reserve above the report threshold / that no muscle forces within the bounds
    balance (the LP); ``residual_force_bw``: the peak pelvis residual force in body weights;
    ``unsupported_frames``: frames with less than :data:`UNSUPPORTED_BW` on the plates; ``peak_kind``: per key, what
    the peaks are ("per cycle", "per stance"). A leg and joint is not physiological when its highest stance peak
    exceeds :func:`verdict_limits` or the leg needs reserves in more than :data:`VERDICT_RESERVE_SHARE` of the frames.
    Returns a dict for ``summary.json`` (``verdict``) with ``lines`` for the terminal and ``title`` for the plots.
    """
    limits = verdict_limits()
    kind = peak_kind or {}
    cycle_kind = CYCLE_PEAKS_PREDICTED if CYCLE_PEAKS_PREDICTED in kind.values() else CYCLE_PEAKS
    legs, flagged = {}, []
    for s in ("r", "l"):
        reserve = int(reserve_frames.get(s, 0))
        many = frames > 0 and reserve > VERDICT_RESERVE_SHARE * frames
        legs[s] = {}
        for joint in limits:
            values = [p for p in peaks.get(f"{joint}_{s}", []) if p is not None and np.isfinite(p)]
            reasons = []
            if values and max(values) > limits[joint]["limit_bw"]:
                reasons.append(
                    f"{joint} peak {max(values):.0f} %BW "
                    f"{kind.get(f'{joint}_{s}', cycle_kind)}, above "
                    f"{limits[joint]['limit_bw']:.0f}"
                )
            if many:
                reasons.append(f"reserves in {reserve} of {frames} frames, more than a quarter")
            legs[s][joint] = {
                "physiological": not reasons,
                "reasons": reasons,
                "stance_peak_bw": max(values) if values else None,
            }
            if reasons:
                flagged.append(f"{SIDE_NAMES[s]} {joint}")
    why = []
    if any(infeasible_frames.get(s, 0) for s in "rl"):
        why.append(
            "frames the muscles cannot balance within their bounds: "
            + ", ".join(f"{SIDE_NAMES[s]} {int(infeasible_frames.get(s, 0))} of {frames}" for s in "rl")
        )
    if residual_force_bw > 1.0:
        why.append(
            f"peak pelvis residual force {residual_force_bw:.2g} body weight (the plates leave more than the "
            f"body's weight unexplained)"
        )
    if unsupported_frames:
        why.append(
            f"{unsupported_frames} of {frames} frames off the plates (less than {UNSUPPORTED_BW:g} body weight on them)"
        )
    rule = (
        f"limits: a peak per complete cycle above hip {limits['hip']['limit_bw']:.0f} / knee {limits['knee']['limit_bw']:.0f} %BW "
        f"(the highest in vivo walking mean + {VERDICT_SD:g} SD), or reserves in more than "
        f"{VERDICT_RESERVE_SHARE:.0%} of a leg's frames; docs/plausibility.md"
    )
    physiological = not flagged
    if physiological:
        lines = [f"verdict: no sign that the loads are not physiological (right and left hip and knee) — {rule}"]
        title = ""
    else:
        lines = [f"verdict: the loads are NOT physiological for this trial: {', '.join(flagged)}"]
        for s in ("r", "l"):
            parts = list(dict.fromkeys(r for v in legs[s].values() for r in v["reasons"]))  # a leg's reserves once
            lines.append(
                f"  {SIDE_NAMES[s]} leg: "
                + ("; ".join(parts) if parts else f"within the limits (its peaks {kind.get(f'hip_{s}', cycle_kind)})")
            )
        if why:
            lines.append("  why: " + "; ".join(why))
        lines.append(f"  ({rule})")
        title = f"NOT PHYSIOLOGICAL for this trial: {', '.join(flagged)} (summary.json verdict)"
    return {
        "physiological": physiological,
        "legs": legs,
        "why": why,
        "not_physiological": flagged,
        "limits": limits,
        "reserve_share_limit": VERDICT_RESERVE_SHARE,
        "lines": lines,
        "title": title,
    }
