"""The loads a gait run is judged by: its contact-force peaks per complete gait cycle and per stance
(:func:`contact_peaks`), and the verdict on them (:func:`run_verdict`; the rule is
:func:`tlem.stages.plausibility.verdict`). :func:`tlem.pipeline.gait.solve_muscles` calls both; ``summary.json``
carries what they return."""

from __future__ import annotations

import numpy as np

from tlem.analyses.in_vivo_loads import REFERENCE_JOINTS
from tlem.io.trial import cycles_inside
from tlem.stages import plausibility


def run_verdict(
    peaks, stance_peaks, shared, feasible, settings, idr, reactions, weight, n, ground: dict, measured
) -> dict:
    """:func:`tlem.stages.plausibility.verdict` on a run's data: the stance peaks per complete cycle on the plates
    (where the run predicted ground reactions, ``ground["predicted_frames"]``, a cycle whose stance they carried
    counts too, and the peaks say so), per complete stance where a side has no cycle; the frames each leg needs a
    reserve in and those the LP flags, the peak pelvis residual force in the frames ``measured`` ((n,) bool: the
    motion measured, :func:`tlem.pipeline.motion.unmeasured_frames`), and the frames off the plates."""
    chosen, kind = {}, {}
    predicted = plausibility.predicted_anywhere(ground)
    cycle_kind = plausibility.CYCLE_PEAKS_PREDICTED if predicted else plausibility.CYCLE_PEAKS
    for key, per_cycle in peaks.items():
        if per_cycle:
            chosen[key], kind[key] = per_cycle, cycle_kind
        else:
            chosen[key] = [x["peak_bw"] for x in stance_peaks.get(key, []) if x["complete"]]
            kind[key] = "per complete stance; no complete cycle"
    reserves = np.abs(np.asarray(shared.reserves, float))
    reserve_frames, infeasible = {}, {}
    for side in "rl":
        columns = [j for j, c in enumerate(settings.balanced) if c.endswith(f"_{side}")]
        reserve_frames[side] = (
            int((reserves[:, columns] > settings.reserve_report_nm).any(axis=1).sum()) if columns else 0
        )
        flags = feasible.side_flags(side)
        infeasible[side] = 0 if flags is None else int(flags.sum())
    vertical = sum((r.force[:, 1] for r in reactions), np.zeros(n)) if reactions else np.zeros(n)
    residual = float(np.abs(idr.residual_force[measured if measured.any() else slice(None)]).max(initial=0.0)) / weight
    return plausibility.verdict(
        chosen,
        n,
        reserve_frames,
        infeasible,
        residual_force_bw=residual,
        peak_kind=kind,
        unsupported_frames=int(np.sum(np.nan_to_num(vertical) < plausibility.UNSUPPORTED_BW * weight)),
    )


def contact_peaks(trial, time, contact, feasible, cycles, weight):
    """Per joint with in vivo references and side (``"hip_r"``): the contact-force peaks (%BW) per complete gait
    cycle on the plates, the same without the frames flagged infeasible (None where all are), and per stance
    (``complete``: both ends seen in the trial and inside the analysed frames, which a ``--time`` window may cut)."""
    n, half = len(time), 0.5 * float(np.median(np.diff(time))) if len(time) > 1 else 0.0  # s: half a frame
    peaks, stance_peaks, feasible_peaks = {}, {}, {}
    for joint in REFERENCE_JOINTS:
        for s in "rl":
            magnitude = np.linalg.norm(contact[f"{joint}_{s}"], axis=1) / weight * 100
            flagged = feasible.side_flags(s)
            flagged = np.zeros(n, bool) if flagged is None else flagged
            per_cycle, per_cycle_feasible = [], []
            # a cycle's peak only where the plates measured its stance (not for marker-detected cycles)
            for c in cycles_inside(cycles[s], time[0], time[-1]):
                inside = (time >= c.start) & (time <= c.end)
                if inside.any():
                    per_cycle.append(float(magnitude[inside].max()))
                    kept = inside & ~flagged  # the same cycle without the frames flagged infeasible (None: all flagged)
                    per_cycle_feasible.append(float(magnitude[kept].max()) if kept.any() else None)
            peaks[f"{joint}_{s}"] = per_cycle
            feasible_peaks[f"{joint}_{s}"] = per_cycle_feasible
            per_stance = []
            for st in trial.stances:
                inside = (time >= st.start) & (time <= st.end)
                if st.side == {"r": "right", "l": "left"}[s] and inside.any():
                    per_stance.append(
                        {
                            "start_s": st.start,
                            "end_s": st.end,
                            "peak_bw": float(magnitude[inside].max()),
                            "complete": bool(
                                st.start_observed
                                and st.end_observed
                                and time[0] - half <= st.start
                                and st.end <= time[-1] + half
                            ),
                        }
                    )
            stance_peaks[f"{joint}_{s}"] = per_stance
    return peaks, stance_peaks, feasible_peaks
