"""Preparation of a lab-frame trial for the model: rotation to the model frame, gap filling,
filtering, resampling of the ground reactions to the marker rate, per-foot loads, events, cycles.

Every setting used is written to ``trial.metadata["prepare"]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from tlem.errors import TlemError
from tlem.io import events as ev
from tlem.io import frames
from tlem.io.filters import DEFAULT_CUTOFF_HZ, DEFAULT_ORDER, lowpass
from tlem.io.gaps import DEFAULT_MAX_GAP_S, fill_gaps
from tlem.io.trial import FootLoad, Markers, Trial, cop_and_free_moment

COP_THRESHOLD_N = 20.0  # project default, see tlem.io.events


def _cutoffs(cutoff: float | None | Mapping[str, float | None], path=None) -> dict[str, float | None]:
    if isinstance(cutoff, Mapping):
        unknown = set(cutoff) - {"markers", "forces"}
        if unknown:
            raise TlemError(f"cut-offs can be set for 'markers' and 'forces', not {sorted(unknown)}", path)
        return {"markers": cutoff.get("markers", DEFAULT_CUTOFF_HZ), "forces": cutoff.get("forces", DEFAULT_CUTOFF_HZ)}
    return {"markers": cutoff, "forces": cutoff}


# The markers' spread in a frame (the largest extent over the three axes, median over frames): the markers of one
# rigid segment are some centimetres apart and a body's span a metre or two, while a lab is some metres across. Below
# MIN_MARKER_SPREAD_M or above MAX_MARKER_SPREAD_M the values are not in the unit the file states (metres labelled
# mm give a body of 2 mm, mm labelled metres one of 2 km). Project bounds, an order of magnitude beyond either side.
MIN_MARKER_SPREAD_M = 0.02
MAX_MARKER_SPREAD_M = 100.0


def check_marker_units(markers, trial) -> None:
    """A TlemError naming the units when the markers' spread is no body's in the unit the file states."""
    pos = np.asarray(markers.positions, float)
    seen = np.isfinite(pos).all(axis=2)
    spreads = [float(np.max(np.ptp(pos[k][seen[k]], axis=0))) for k in range(len(pos)) if seen[k].sum() >= 2]
    if not spreads:
        return
    spread = float(np.median(spreads))
    unit = trial.metadata.get("point_units") or trial.metadata.get("units_in_file") or "the file's unit"
    if spread < MIN_MARKER_SPREAD_M:
        raise TlemError(
            f"the markers span {1000 * spread:.3g} mm (median frame, read as {unit}): no body is that "
            f"small; values in metres labelled {unit}? check the file's units (POINT:UNITS, the TRC's "
            "Units), not the labels",
            trial.path,
        )
    if spread > MAX_MARKER_SPREAD_M:
        raise TlemError(
            f"the markers span {spread:.3g} m (median frame, read as {unit}): no lab is that large; values "
            f"in mm labelled {unit}? check the file's units (POINT:UNITS, the TRC's Units)",
            trial.path,
        )


def prepare(
    trial: Trial,
    *,
    vertical: str | None = None,
    cutoff: float | None | Mapping[str, float | None] = DEFAULT_CUTOFF_HZ,
    order: int = DEFAULT_ORDER,
    cop_threshold: float = COP_THRESHOLD_N,
    stance_threshold: float = ev.STANCE_THRESHOLD_N,
    min_stance: float = ev.MIN_STANCE_S,
    max_gap: float = DEFAULT_MAX_GAP_S,
    kinetics: bool = False,
) -> Trial:
    """Return a new trial in the model frame, filtered, with per-foot loads, events and cycles.

    Parameters
    ----------
    trial:
        A lab-frame trial from :func:`tlem.io.read_trial`.
    vertical:
        The lab's up axis (``"z"``, ``"+y"``, ``"-x"``); None detects it from the plates (their
        normals), else from the markers (recorded, with a warning).
    cutoff:
        Low-pass cut-off in Hz for markers and forces (zero-lag Butterworth), or a mapping
        ``{"markers": ..., "forces": ...}``; None switches a filter off. Default 5 Hz (thesis
        ch. 5.2.3).
    order:
        Order of one Butterworth pass (2, thesis ch. 5.2.3).
    cop_threshold:
        N; the CoP of each foot is NaN (and its free moment 0) where its vertical force is at or
        below it.
    stance_threshold, min_stance:
        N and s for the stance detection on the raw plate signals.
    max_gap:
        s; interior marker gaps up to this long are filled by a cubic spline, longer ones reported.
    kinetics:
        Require force plates (TlemError without them).

    Returns
    -------
    Trial
        ``frame == "model"``: markers (m, model frame, filtered, at the marker rate), plates
        (filtered, resampled to the marker rate when there are markers, zero outside stance),
        ``feet`` per side (force N, CoP m, free moment N·m about the vertical y), stances, events,
        cycles, gaps; ``metadata["rotation_lab_to_model"]`` and ``metadata["prepare"]``.
    """
    if trial.frame != "lab":
        raise TlemError("this trial is already prepared (frame 'model')", trial.path)
    if kinetics and not trial.plates:
        raise TlemError("kinetics asked for, but the trial has no force plates or ground reactions", trial.path)
    cut = _cutoffs(cutoff, trial.path)
    warnings = list(trial.warnings)
    settings: dict[str, Any] = {
        "cutoff_Hz": cut,
        "butterworth_order": order,
        "filter": "scipy.signal.sosfiltfilt (zero lag)",
        "cop_threshold_N": cop_threshold,
        "stance_threshold_N": stance_threshold,
        "min_stance_s": min_stance,
        "max_gap_s": max_gap,
    }
    markers = trial.markers
    if markers is not None and not np.isfinite(markers.positions).any():
        raise TlemError("every marker is missing in every frame", trial.path)
    if markers is not None:
        check_marker_units(markers, trial)

    R = _model_rotation(trial, vertical, settings, warnings)
    new_markers, gaps = _prepared_markers(trial, R, cut["markers"], order, max_gap, warnings)

    # ---- stances on the raw plates
    stances, swarn = ev.detect_stances(trial.plates, markers, threshold=stance_threshold, min_duration=min_stance)
    warnings.extend(swarn)

    plates = _prepared_plates(trial, stances, R, cut["forces"], order, cop_threshold, warnings)
    feet = _foot_loads(plates, stances, cop_threshold)
    unassigned = [s for s in stances if s.side is None]
    if unassigned:
        warnings.append(f"{len(unassigned)} stance phases not assigned to a foot: not in the per-foot loads")
    cycles, plate_events, file_events, marker_used = _events_and_cycles(trial, stances, new_markers, settings, warnings)
    cycles.sort(key=lambda c: c.start)
    meta = dict(trial.metadata)
    meta["rotation_lab_to_model"] = R.tolist()
    meta["frame"] = "model: y up, x along the walking direction, z to the right (DESIGN §3)"
    meta["prepare"] = settings
    return replace(
        trial,
        frame="model",
        markers=new_markers,
        plates=tuple(plates),
        events=tuple(sorted(plate_events + file_events + marker_used, key=lambda e: e.time)),
        metadata=meta,
        feet=feet,
        stances=tuple(stances),
        cycles=tuple(cycles),
        gaps=tuple(gaps),
        warnings=tuple(dict.fromkeys(warnings)),
    )


def _model_rotation(trial: Trial, vertical, settings: dict, warnings: list) -> np.ndarray:
    """The rotation lab -> model frame: the vertical (declared, from the plates' normals, else from the markers) and
    the heading (:func:`tlem.io.frames.heading`); how each was found goes into ``settings``."""
    markers = trial.markers
    if vertical is not None:
        up = frames.parse_axis(vertical, trial.path)
        settings["vertical"] = {"axis": vertical, "source": "declared"}
    elif trial.plates:
        normals = np.array([p.normal for p in trial.plates])
        mean = normals.mean(axis=0)
        if np.min(normals @ (mean / np.linalg.norm(mean))) < np.cos(np.radians(10)):
            raise TlemError("the force plates' normals disagree by more than 10°; declare the vertical", trial.path)
        up = frames.snap(mean)
        settings["vertical"] = {"axis": up.tolist(), "source": "force plates"}
    elif markers is not None:
        up = frames.vertical_from_markers(markers)
        settings["vertical"] = {"axis": up.tolist(), "source": "markers (tallest extent per frame)"}
        # only tlem inspect declares it (--vertical); a run's words must not point to an option it does not have
        warnings.append(
            "vertical guessed from the markers' spread (no force plates to take it from): check the posture with "
            "`tlem view`"
        )
    else:
        raise TlemError("nothing to prepare: no markers and no force plates", trial.path)
    xdir, how = frames.heading(markers, up)
    R = frames.rotation(up, xdir)
    settings["heading"] = how
    return R


def _prepared_markers(
    trial: Trial, R: np.ndarray, cutoff: float | None, order: int, max_gap: float, warnings: list
) -> tuple[Markers | None, list]:
    """The markers gap-filled (up to ``max_gap`` s), low-pass filtered (``cutoff`` Hz, None: not) and rotated to the
    model frame, and the gaps; None without markers."""
    markers = trial.markers
    gaps = []
    new_markers = None
    if markers is not None:
        filled, gaps = fill_gaps(markers, max_gap)
        pos = filled.positions
        if cutoff is not None:
            try:
                pos = lowpass(pos, markers.rate, cutoff, order, axis=0)
            except ValueError as error:
                raise TlemError(f"markers: {error}", trial.path) from None
        new_markers = Markers(markers.names, markers.time, pos @ R.T)
        long = [g for g in gaps if not g.filled]
        if long:
            warnings.append(f"{len(long)} marker gaps not filled (longer than {max_gap:g} s or at an edge)")
    return new_markers, gaps


def _prepared_plates(
    trial: Trial, stances, R: np.ndarray, cutoff: float | None, order: int, cop_threshold: float, warnings: list
) -> list:
    """The plates filtered at their rate (``cutoff`` Hz, None: not), resampled to the marker rate, zero outside
    their stances, rotated to the model frame, with their CoP and free moment."""
    markers = trial.markers
    target = markers.time if markers is not None else None
    plates = []
    for plate in trial.plates:
        force, moment = plate.force, plate.moment
        if cutoff is not None:
            try:
                force = lowpass(force, plate.rate, cutoff, order)
                moment = lowpass(moment, plate.rate, cutoff, order)
            except ValueError as error:
                raise TlemError(f"{plate.name}: {error}", trial.path) from None
        t = plate.time if target is None else target
        if target is not None:
            inside = (t >= plate.time[0] - 1e-9) & (t <= plate.time[-1] + 1e-9)
            if not inside.all():
                warnings.append(
                    f"{plate.name}: the ground reactions cover {plate.time[0]:.3f}–{plate.time[-1]:.3f} s, "
                    f"the markers {t[0]:.3f}–{t[-1]:.3f} s; zero force outside"
                )
            force = np.column_stack([np.interp(t, plate.time, force[:, j], left=0, right=0) for j in range(3)])
            moment = np.column_stack([np.interp(t, plate.time, moment[:, j], left=0, right=0) for j in range(3)])
        on = np.zeros(len(t), bool)
        for s in stances:
            if s.plate == plate.name:
                on |= (t >= s.start - 1e-9) & (t <= s.end + 1e-9)
        force = np.where(on[:, None], force, 0.0)
        moment = np.where(on[:, None], moment, 0.0)
        f_m, m_m, o_m = force @ R.T, moment @ R.T, R @ plate.origin
        n_m = R @ plate.normal
        cop, free = cop_and_free_moment(f_m, m_m, o_m, n_m, plate.surface_height, cop_threshold)
        corners = plate.corners @ R.T if plate.corners is not None else None
        plates.append(
            replace(
                plate, time=t, force=f_m, moment=m_m, origin=o_m, cop=cop, free_moment=free, normal=n_m, corners=corners
            )
        )
    return plates


def _foot_loads(plates, stances, cop_threshold: float) -> dict:
    """Per foot with a stance: the sum of its plates' loads over its stances (force N, CoP m, free moment N·m)."""
    feet = {}
    for side in ("right", "left"):
        mine = [s for s in stances if s.side == side]
        if not mine:
            continue
        t = plates[0].time
        F = np.zeros((len(t), 3))
        M0 = np.zeros((len(t), 3))
        hw = np.zeros(len(t))
        for plate in plates:
            on = np.zeros(len(t), bool)
            for s in mine:
                if s.plate == plate.name:
                    on |= (t >= s.start - 1e-9) & (t <= s.end + 1e-9)
            if not on.any():
                continue
            w = on[:, None]
            F += np.where(w, plate.force, 0.0)
            M0 += np.where(w, plate.moment + np.cross(plate.origin, plate.force), 0.0)
            hw += np.where(on, np.abs(plate.force[:, 1]) * plate.surface_height, 0.0)
        fy = np.abs(F[:, 1])
        height = float(np.sum(hw) / np.sum(fy)) if np.sum(fy) > 0 else 0.0
        cop, free = cop_and_free_moment(F, M0, np.zeros(3), np.array([0.0, 1.0, 0.0]), height, cop_threshold)
        feet[side] = FootLoad(side, t, F, cop, np.nan_to_num(free))
    return feet


def _no_cycle_reason(side: str, plate_events, file_events, detected, zeni: dict, markers) -> str:
    """Why a side has no complete cycle (two foot strikes of the foot with its foot off between): what each source
    of events gave (``tlem inspect`` prints it)."""
    strikes = sum(e.name == "foot_strike" for e in plate_events)
    parts = [
        f"the plates {strikes} foot strike{'s' if strikes != 1 else ''}",
        f"the file {sum(e.side == side and e.name == 'foot_strike' for e in file_events)}",
    ]
    if markers is None:
        parts.append("no markers")
    elif side not in zeni or zeni[side] == "no heel or no toe marker":
        parts.append("the markers: " + zeni.get(side, "no pelvis reference (sacral, PSIS or ASIS markers)"))
    else:
        found = sum(e.name == "foot_strike" for e in (detected or []))
        names = [n.strip() for n in zeni[side].replace("heel ", "").replace("toe ", "").replace(";", ",").split(",")]
        empty = [
            n
            for n in names
            if n in markers.names and not np.isfinite(markers.positions[:, markers.names.index(n), 0]).any()
        ]
        parts.append(
            f"the markers (Zeni et al. 2008; {zeni[side]}) {found}"
            + (f": {', '.join(empty)} empty in every frame" if empty else "")
        )
    return "foot strikes found: " + ", ".join(parts)


def _events_and_cycles(trial: Trial, stances, new_markers, settings: dict, warnings: list):
    """(cycles, plate events, file events, marker events used): per side the cycles from the plates, else the file's
    events, else the markers (Zeni et al. 2008, completed by the plates' events); how, in ``settings``."""
    plate_events = ev.stance_events(stances)
    file_events, fwarn = ev.file_events(trial.events)
    warnings.extend(fwarn)
    cycles, marker_used, sources, why = [], [], {}, {}
    detected, zeni = ev.marker_events(new_markers) if new_markers is not None else ({}, {})
    for side in ("right", "left"):
        mine = [e for e in plate_events if e.side == side]
        got = ev.cycles_from_events(mine, "plates", stances)
        if not got:
            got = ev.cycles_from_events([e for e in file_events if e.side == side], "file", stances)
        if not got and detected.get(side):
            combined = ev.with_plate_events(detected[side], mine)
            got = ev.cycles_from_events(combined, "markers", stances)
            if got:
                marker_used.extend(e for e in combined if e.source == "markers")
                timed = {(e.name, e.time): e.source for e in combined}
                got = [
                    replace(
                        c,
                        source="+".join(
                            sorted(
                                {
                                    timed[k]
                                    for k in (
                                        ("foot_strike", c.start),
                                        ("foot_strike", c.end),
                                        ("foot_off", c.foot_off),
                                    )
                                    if k in timed
                                },
                                reverse=True,
                            )
                        ),
                    )
                    for c in got
                ]
        cycles.extend(got)
        sources[side] = got[0].source if got else None
        if not got:
            why[side] = _no_cycle_reason(side, mine, file_events, detected.get(side), zeni, new_markers)
    settings["cycles"] = {
        "source_per_side": sources,
        "priority": ["plates", "file", "markers"],
        "event_match_s": ev.EVENT_MATCH_S,
    }
    if why:
        settings["cycles"]["none_because"] = why
    if marker_used:
        settings["cycles"]["marker_events"] = zeni | {
            "min_stride_s": ev.MIN_STRIDE_S,
            "min_excursion_m": ev.MIN_EXCURSION_M,
        }
        warnings.append(
            "gait events detected from the markers (Zeni et al. 2008) for the "
            + " and ".join(sorted({e.side for e in marker_used}))
            + " foot: the file and the plates give no cycle"
        )
    return cycles, plate_events, file_events, marker_used
