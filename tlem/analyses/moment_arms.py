"""Moment-arm curves and path checks on the TLEM muscle set (thesis ch. 3).

Moment arms follow DESIGN §3: r = -dL/dq (m), positive when shortening the element increases the
coordinate (e.g. a positive hip-flexion moment arm flexes the hip).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tlem.errors import TlemError

MAX_RANGE_ANGLES = 100_000  # --range: more angles than a curve needs (0.001 deg steps over 100 deg)


def parse_range(text: str) -> np.ndarray:
    """``START:STOP[:STEP]`` in degrees (STOP included; default step 1) -> angles in degrees."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise TlemError(f"--range expects START:STOP[:STEP] in degrees, got {text!r}") from None
    if len(values) not in (2, 3) or not all(np.isfinite(values)) or (len(values) == 3 and values[2] <= 0):
        raise TlemError(f"--range expects START:STOP[:STEP] in degrees, finite, with a positive step, got {text!r}")
    start, stop = values[:2]
    step = values[2] if len(values) == 3 else 1.0
    n = int(np.floor(abs(stop - start) / step + 1e-9)) + 1
    if n > MAX_RANGE_ANGLES:  # a step of 1e-12 asked numpy for 655 TiB
        raise TlemError(f"--range {text!r} gives {n:,} angles, more than {MAX_RANGE_ANGLES:,}: take a larger step")
    return start + np.sign(stop - start or 1.0) * step * np.arange(n)


def parse_at(items: list[str] | None) -> dict[str, float]:
    """``COORD=DEG`` items -> {coordinate: degrees}."""
    out = {}
    for item in items or []:
        name, _, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise TlemError(f"--at expects COORD=DEG, got {item!r}") from None
    return out


def check_coordinate(model, name: str) -> int:
    if name not in model.coordinate_names[6:]:
        raise TlemError(f"unknown coordinate {name!r}; joint coordinates: {', '.join(model.coordinate_names[6:])}")
    return model.coordinate_names.index(name)


#: How far past a joint's range (the model's limits, Boone & Azen's active ranges) an angle may be asked for, deg:
#: the margin inverse kinematics gets by default (RunSettings.ik_limit_margin_deg), since gait exceeds the active
#: ranges; beyond it the posture is not one a joint takes.
RANGE_MARGIN_DEG = 15.0


def check_in_range(model, name: str, degrees, option: str) -> None:
    """Refuse angles of a joint coordinate further than RANGE_MARGIN_DEG outside its range (one line)."""
    if name not in model.coordinate_names[6:]:
        return  # the pelvis's coordinates (and unknown names, refused elsewhere) have no joint range
    info = model.coordinates[model.coordinate_names.index(name)]
    lo, hi = np.rad2deg(info.range)
    values = np.atleast_1d(np.asarray(degrees, float))
    bad = values[(values < lo - RANGE_MARGIN_DEG) | (values > hi + RANGE_MARGIN_DEG)]
    if bad.size:
        worst = bad[np.argmax(np.abs(bad - 0.5 * (lo + hi)))]  # the farthest, e.g. the end the user typed
        raise TlemError(
            f"{option}: {name} = {worst:g}° lies outside its range {lo:.1f} to {hi:.1f}° (angles up to "
            f"{RANGE_MARGIN_DEG:g}° beyond it are taken)"
        )


def select_elements(model, muscle: str) -> np.ndarray:
    index = model.muscles.select(muscle)
    if index.size == 0:
        groups = sorted(set(model.muscles.mmodel.tags["group"]))
        raise TlemError(f"no muscle element, part or group named {muscle!r}; groups: {', '.join(groups)}")
    return index


def moment_arm_curve(
    model, muscle: str, coordinate: str, angles_deg: np.ndarray, at: dict[str, float] | None = None
) -> tuple[list[str], np.ndarray]:
    """Moment arms (m) of the elements of ``muscle`` about ``coordinate`` over ``angles_deg``.

    The other coordinates are zero (neutral posture) unless set in ``at`` (degrees).
    Returns the element names and an array (len(angles), n_elements).
    """
    column = check_coordinate(model, coordinate)
    index = select_elements(model, muscle)
    at = dict(at or {})
    if coordinate in at:  # it is swept: a fixed value would be overwritten unseen
        raise TlemError(f"--at {coordinate}: that is the coordinate the curve sweeps; --at fixes the others")
    for name in at:
        check_coordinate(model, name)
        check_in_range(model, name, at[name], "--at")
    check_in_range(model, coordinate, angles_deg, "--range")
    curves = np.empty((len(angles_deg), index.size))
    for k, angle in enumerate(angles_deg):
        q = model.configuration({**at, coordinate: float(angle)}, degrees=True)
        curves[k] = model.muscles.moment_arms(q)[index, column]
    return [model.muscles.names[i] for i in index], curves


@dataclass
class PathProblem:
    element: str
    kind: str  # "nan", "length jump", "moment-arm jump", "inside surface", "wrap over pi"
    coordinate: str
    angle_deg: float
    detail: str


@dataclass
class PathCheck:
    problems: list[PathProblem] = field(default_factory=list)
    sweeps: int = 0
    configurations: int = 0

    @property
    def ok(self) -> bool:
        return not self.problems


def check_paths(model, step_deg: float = 1.0, length_tolerance: float = 2e-4, arm_jump: float = 0.005) -> PathCheck:
    """Sweep every joint coordinate over its range and look for path problems.

    Each coordinate is swept in ``step_deg`` steps with the others neutral; the hip's three
    coordinates also in pairs (each swept at -30, 0 and +30 degrees of the others, within range).
    Flags, per element: NaN lengths or moment arms; a length change between steps that the moment
    arms do not predict (|dL + (r_k + r_k+1)/2 dq| > ``length_tolerance`` m: a jump); a moment-arm
    change above ``arm_jump`` m per step; a path end point inside its wrapping surface; a wrap angle above pi
    (a path on the wrong side).
    """
    mu = model.muscles
    mm = mu.mmodel
    names = model.coordinate_names
    result = PathCheck()
    seen: set[tuple[str, str]] = set()
    sweeps: list[tuple[str, dict[str, float]]] = [(c.name, {}) for c in model.coordinates[6:]]
    for side in "rl":
        hip = [f"hip_flexion_{side}", f"hip_adduction_{side}", f"hip_rotation_{side}"]
        for swept in hip:
            for other in hip:
                if other != swept:
                    for value in (-30.0, 30.0):
                        sweeps.append((swept, {other: value}))

    def report(element, kind, coord, angle, detail):
        if (element, kind) not in seen:
            seen.add((element, kind))
            result.problems.append(PathProblem(element, kind, coord, float(angle), detail))

    for coordinate, at in sweeps:
        info = model.coordinates[names.index(coordinate)]
        lo, hi = np.rad2deg(info.range)
        at = {k: float(np.clip(v, *np.rad2deg(model.coordinates[names.index(k)].range))) for k, v in at.items()}
        angles = np.arange(lo, hi + 1e-9, step_deg)
        column = names.index(coordinate)
        previous = None
        result.sweeps += 1
        for angle in angles:
            q = model.configuration({**at, coordinate: float(angle)}, degrees=True)
            lengths, _, arms = mu.kinematics(q)
            data = mu._mdata
            result.configurations += 1
            bad = ~(np.isfinite(lengths) & np.isfinite(arms).all(axis=1))
            for i in np.flatnonzero(bad):
                report(mu.names[i], "nan", coordinate, angle, "length or moment arm is NaN")
            for w in np.flatnonzero(data.inside):
                report(
                    mu.names[mm.wrap_element[w]],
                    "inside surface",
                    coordinate,
                    angle,
                    f"a path point lies inside wrapping surface {mm.wrap_surface[w]}",
                )
            for w in np.flatnonzero(data.wrap_angles > np.pi):
                report(
                    mu.names[mm.wrap_element[w]],
                    "wrap over pi",
                    coordinate,
                    angle,
                    f"wrap angle {np.rad2deg(data.wrap_angles[w]):.0f} deg over {mm.wrap_surface[w]}",
                )
            r = arms[:, column]
            if previous is not None:
                l0, r0, a0 = previous
                dq = np.deg2rad(angle - a0)
                residual = np.abs((lengths - l0) + 0.5 * (r + r0) * dq)
                for i in np.flatnonzero(residual > length_tolerance):
                    report(
                        mu.names[i],
                        "length jump",
                        coordinate,
                        angle,
                        f"length changed {1000 * (lengths[i] - l0[i]):+.2f} mm, moment arms predict "
                        f"{-1000 * 0.5 * (r[i] + r0[i]) * dq:+.2f} mm",
                    )
                for i in np.flatnonzero(np.abs(r - r0) > arm_jump):
                    report(
                        mu.names[i],
                        "moment-arm jump",
                        coordinate,
                        angle,
                        f"moment arm {1000 * r0[i]:.1f} -> {1000 * r[i]:.1f} mm in {step_deg:g} deg",
                    )
            previous = (lengths, r, angle)
    return result
