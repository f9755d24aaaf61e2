"""Ground reactions predicted from the motion (issue 32): contact actuators under the feet in the load sharing.

:func:`contact_actuators` finds the floor (height and, on a treadmill, the belt's velocity) from the motion
(:func:`tlem.model.foot_contact.floor_motion`), puts the TLEM foot's contact points on it
(:func:`tlem.model.foot_contact.foot_contact_points`) and gives, per frame, their rows on the pelvis's six free-flyer
coordinates and the balanced ones (:mod:`muscles.contact`), with the generalised forces of the motion without any
external load (RNEA of q, v, a). After the load sharing, :func:`predicted_reactions` turns the actuators' forces into
per-foot :class:`tlem.stages.inverse_dynamics.GroundReaction` (force, a centre of pressure on the floor, the free
moment about it: together exactly the actuators' wrench), :func:`dynamics_with` redoes the inverse dynamics with them,
and :func:`compare_with_plates` compares them with measured reactions per stance.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from muscles.contact import ContactFrame, ContactPoints, with_contacts
from tlem.io.filters import DEFAULT_ORDER, lowpass
from tlem.io.prepare import COP_THRESHOLD_N
from tlem.io.trial import cop_and_free_moment
from tlem.model.foot_contact import floor_motion, foot_contact_points
from tlem.stages.inverse_dynamics import GroundReaction, InverseDynamicsResult, JointForces, ground_reaction_forces

__all__ = [
    "ContactRows",
    "GroundPrediction",
    "contact_actuators",
    "predicted_reactions",
    "dynamics_with",
    "compare_with_plates",
    "plate_coverage",
    "combined_reactions",
    "weak_residual_loads",
    "band_limited",
    "filters_reactions",
]

#: The free flyer's six velocity indices (the pelvis's equations).
ROOT = (0, 1, 2, 3, 4, 5)
#: Strength of the weak pelvis residuals, N or N·m: AnyBody's ``WeakResiduals.any`` (``AnyBody/GRF-prediction``,
#: commit 0ab8290: six push/pull "muscles" from the pelvis to the ground, ``F0 = 10``, recruited with the muscles
#: and contacts so that the solver does not fail where nothing else balances the pelvis).
WEAK_RESIDUAL_STRENGTH = 10.0
#: Whether runs add the weak residuals (default off). AnyBody adds them so that "the recruitment solver will only
#: activate them if nothing else can balance the model" (the repository's README). In tlem's criterion (energy,
#: normalised per newton, :mod:`muscles.sharing`) a strength-10 actuator costs F²/20: at 40 N no more than a
#: fully active large muscle, so they would carry loads the contacts and muscles can carry (on subject01 they take
#: up to 71 N where the pelvis reserves alone need 40 N at most). The intent is what the pelvis's reserves do
#: (an exact L1 penalty, zero wherever anything else balances), so those are the default;
#: ``scripts/validate_grf_prediction.py`` measures the weak residuals as a variant.
WEAK_RESIDUALS = False
#: A plate carries a foot in the frames its vertical force exceeds this, N (the stance threshold of
#: :func:`compare_with_plates`).
MEASURED_N = 20.0
#: A foot standing off the plates for at least this long, s, makes ``--grf auto`` predict (shorter: a plate's stance
#: edge, the foot already slow and low while the plate reads under :data:`MEASURED_N`).
MIN_UNMEASURED_S = 0.1


class ContactRows:
    """Per frame of a trial, the contact actuators' rows on ``coords`` and their costs and bounds, built when asked
    for (``rows[k]``: (R (n_act, len(coords)), h, g, lo, up), :func:`muscles.contact.with_contacts`), so that a long
    recording never holds every frame's :class:`muscles.contact.ContactFrame` (contact Jacobians among them) or rows
    at once: the load sharing (:meth:`muscles.sharing.LoadSharing.solve_trial`) asks for each frame's as it solves it.

    ``point_enabled`` (n, n_points) bool: where a point's actuators may act (their upper bounds 0 elsewhere; None:
    everywhere); ``weak_residuals``: AnyBody's weak pelvis residuals appended after the contacts."""

    def __init__(self, points: ContactPoints, q, v, coords, weak_residuals: bool, point_enabled=None):
        self.points = points
        self.q = np.asarray(q, float)
        self.v = np.asarray(v, float)
        self.coords = list(coords)
        self.weak_residuals = bool(weak_residuals)
        self.point_enabled = None if point_enabled is None else np.asarray(point_enabled, bool)
        self._data = points.model.createData()

    def __len__(self) -> int:
        return self.q.shape[0]

    def frame(self, k: int) -> ContactFrame:
        """Frame k's contact actuators (:meth:`muscles.contact.ContactPoints.frame`)."""
        return self.points.frame(self._data, self.q[k], self.v[k])

    def unbounded(self, k: int):
        """Frame k's :class:`ContactFrame` and its rows (R, h, g, lo, up) before :attr:`point_enabled` applies."""
        fr = self.frame(k)
        R, h, g, lo, up = with_contacts(fr, self.coords)
        if self.weak_residuals:
            R, h, g, lo, up = _with_weak_residuals(R, h, g, lo, up, len(self.coords))
        return fr, (R, h, g, lo, up)

    def __getitem__(self, k: int):
        _, (R, h, g, lo, up) = self.unbounded(k)
        if self.point_enabled is not None:
            # the weak residuals (after the contacts) keep their bounds
            off = np.repeat(~self.point_enabled[k], self.points.k)
            up = np.concatenate([np.where(off, 0.0, up[: off.size]), up[off.size :]])
        return R, h, g, lo, up

    def __iter__(self):
        return (self[k] for k in range(len(self)))


@dataclass
class GroundPrediction:
    """The contact actuators of a trial.

    points: the contact points; floor_y: floor height, m (world y); belt: floor surface velocity, m/s (world);
    positions: (n, n_points, 3) the points' world positions per frame, m; coords: the velocity indices of the load
    sharing's equations (ROOT, then the balanced coordinates); rows: per frame (rows, h, g, lo, up) on ``coords``,
    built as asked for (:class:`ContactRows`); structure: (n_act, len(coords)) bool, the rows' nonzeros in some frame;
    tau0: (n, nv) RNEA without external loads."""

    points: ContactPoints
    floor_y: float
    belt: np.ndarray
    positions: np.ndarray
    coords: list
    rows: ContactRows
    structure: np.ndarray
    tau0: np.ndarray
    n_contacts: int = 0
    enabled: dict | None = None
    weak_residuals: bool = False


def contact_actuators(
    model,
    dynamics: InverseDynamicsResult,
    balanced: list[int],
    measured=None,
    unmeasured: dict | None = None,
    weak_residuals: bool | None = None,
) -> GroundPrediction:
    """Contact actuators under both feet for every frame of ``dynamics`` (module docstring).

    ``measured`` and ``unmeasured`` (``--grf auto``): the per-foot :class:`GroundReaction` the plates measured, and
    per side the frames the foot stands off the plates (:func:`unmeasured_stance`). A foot's contacts are on over
    each contact episode (frames with a node of nonzero strength factor that no plate carries, in one run) holding an
    unmeasured stance frame, and off elsewhere; where they are off, the foot's measured reaction enters the
    generalised forces (RNEA with it). So the swing foot, or one a plate carries, cannot take up what the plates and
    the motion leave unbalanced on the pelvis (that stays on the pelvis's reserves, as with the plates alone).
    None: every foot predicted in every frame. ``weak_residuals``: AnyBody's weak pelvis residuals
    (:data:`WEAK_RESIDUAL_STRENGTH`) appended after the contacts, costed as a contact of that strength (None:
    :data:`WEAK_RESIDUALS`).

    One pass over the frames keeps what is needed of them (the points' positions and strength factors, the rows'
    nonzeros); each frame's rows are built again when the load sharing asks for them (:class:`ContactRows`)."""
    if weak_residuals is None:
        weak_residuals = WEAK_RESIDUALS
    pm = model.pin_model
    data = pm.createData()
    floor_y, belt = floor_motion(model, dynamics.q, dynamics.v)
    points = foot_contact_points(model, floor_y, floor_velocity=belt)
    coords = list(ROOT) + [int(j) for j in balanced]
    passing = ContactRows(points, dynamics.q, dynamics.v, coords, weak_residuals)
    n = len(passing)
    positions, factors, structure = np.empty((n, points.n, 3)), np.empty((n, points.n)), None
    for k in range(n):
        fr, (R, *_) = passing.unbounded(k)
        positions[k], factors[k] = fr.positions, fr.factors
        nonzero = np.abs(R) > 1e-12
        structure = nonzero if structure is None else structure | nonzero
    if structure is None:
        structure = np.zeros((points.n_actuators + (2 * len(ROOT) if weak_residuals else 0), len(coords)), bool)
    side_of_point = np.array([nm.rsplit("_", 1)[1] for nm in points.names])
    enabled = {side: np.ones(n, bool) for side in SIDES}
    if measured is not None:
        coverage = plate_coverage(measured, n)
        for side in SIDES:
            possible = (factors[:, side_of_point == side] > 0).any(axis=1) & ~coverage[side]
            enabled[side] = np.zeros(n, bool)
            for a, b in _runs(possible):
                if unmeasured is not None and unmeasured[side][a:b].any():
                    enabled[side][a:b] = True
    point_enabled = np.stack([enabled[s_] for s_ in side_of_point], axis=1)
    rows = ContactRows(points, dynamics.q, dynamics.v, coords, weak_residuals, point_enabled)
    shown = [_only(gr, ~enabled[gr.side]) for gr in (measured or [])]
    tau0 = np.zeros((n, pm.nv))
    for k in range(n):
        pin.forwardKinematics(pm, data, dynamics.q[k])
        fext = ground_reaction_forces(model, data, shown, k)
        tau0[k] = pin.rnea(pm, data, dynamics.q[k], dynamics.v[k], dynamics.a[k], fext)
    return GroundPrediction(
        points, floor_y, belt, positions, coords, rows, structure, tau0, points.n_actuators, enabled, weak_residuals
    )


SIDES = ("r", "l")


def _with_weak_residuals(R, h, g, lo, up, n_coords):
    """Twelve weak residuals (push and pull on each of the six pelvis equations) after the actuators."""
    W = np.zeros((2 * len(ROOT), n_coords))
    for i, j in enumerate(ROOT):
        W[2 * i, j], W[2 * i + 1, j] = 1.0, -1.0
    m = W.shape[0]
    return (
        np.vstack([R, W]),
        np.concatenate([h, np.full(m, 1.0 / WEAK_RESIDUAL_STRENGTH)]),
        np.concatenate([g, np.zeros(m)]),
        np.concatenate([lo, np.zeros(m)]),
        np.concatenate([up, np.full(m, 1e6)]),
    )


def weak_residual_loads(prediction: GroundPrediction, contact_forces) -> np.ndarray:
    """The weak residuals' net loads on the six pelvis equations per frame, (n, 6) N or N·m (zero without them)."""
    x = np.asarray(contact_forces, float)[:, prediction.n_contacts :]
    if x.shape[1] == 0:
        return np.zeros((x.shape[0], len(ROOT)))
    return x[:, 0::2] - x[:, 1::2]


def plate_coverage(measured: list[GroundReaction], n: int, threshold_n: float = MEASURED_N) -> dict:
    """Per side ("r", "l"), the frames (n,) bool in which a plate carries the foot: its measured vertical force
    above ``threshold_n`` N. A side without a measured reaction is carried nowhere."""
    out = {side: np.zeros(n, bool) for side in SIDES}
    for gr in measured:
        out[gr.side] = np.nan_to_num(np.asarray(gr.force[:, 1], float)) > threshold_n
    return out


def unmeasured_stance(motion, min_s: float = MIN_UNMEASURED_S) -> dict:
    """Per side, the frames (n,) bool in which the foot stands on the floor (a contact point at full strength:
    :func:`muscles.contact.strength_factor` 1, near the floor found from the motion and slow) and no plate carries
    it (:func:`plate_coverage`), in contact episodes (frames with a point of nonzero strength no plate carries, in one
    run) that hold at least ``min_s`` seconds of them (shorter ones are a plate's stance edges) or are cut by the
    trial's first or last frame (:func:`long_runs`). Counted over the episode, not in one run of full strength: a
    frame of the stance at 0.996 (a marker's jitter in the foot's speed) would otherwise split it into runs too short
    to count (the c3d.org trial's right stance at 2.04-2.20 s)."""
    idr = motion.dynamics
    floor_y, belt = floor_motion(motion.model, idr.q, idr.v)
    points = foot_contact_points(motion.model, floor_y, floor_velocity=belt)
    data = motion.model.pin_model.createData()
    # (n, n_points); a frame's contact data at a time (not the whole trial's ContactFrames, their contact Jacobians among them)
    factors = np.array([points.frame(data, q, v).factors for q, v in zip(idr.q, idr.v, strict=False)])
    side_of_point = np.array([nm.rsplit("_", 1)[1] for nm in points.names])
    n = factors.shape[0]
    coverage = plate_coverage(motion.reactions, n)
    dt = float(np.median(np.diff(motion.time))) if n > 1 else 1.0
    out = {}
    for side in SIDES:
        foot = factors[:, side_of_point == side]
        standing = (foot >= 1.0).any(axis=1) & ~coverage[side]
        out[side] = long_runs(standing, dt, min_s, within=(foot > 0.0).any(axis=1) & ~coverage[side])
    return out


def long_runs(mask, dt: float, min_s: float, within=None):
    """``mask`` (n,) bool with only the frames kept that lie in a run of ``within`` (n,) bool (default: ``mask``
    itself; a frame of ``mask`` always counts as one of ``within``) holding at least ``min_s`` seconds of ``mask``
    (``dt``: s per frame), or in a run that touches the first or the last frame whatever its length: the trial (or
    its ``--time`` window) cuts it, so it lasts longer than what is seen of it."""
    mask = np.asarray(mask, bool)
    within = mask if within is None else np.asarray(within, bool) | mask
    out = np.zeros(mask.shape[0], bool)
    for a, b in _runs(within):
        if mask[a:b].sum() * dt >= min_s or a == 0 or b == mask.shape[0]:
            out[a:b] = mask[a:b]
    return out


def _only(gr: GroundReaction, keep) -> GroundReaction:
    """The reaction in the frames ``keep``, zero (and no centre of pressure) elsewhere."""
    k = np.asarray(keep, bool)[:, None]
    return GroundReaction(
        gr.side, np.where(k, gr.force, 0.0), np.where(k, gr.cop, np.nan), np.where(k, gr.free_moment, 0.0)
    )


def combined_reactions(predicted: list[GroundReaction], measured: list[GroundReaction], coverage: dict):
    """Per foot the measured reaction where a plate carries it (``coverage``), the predicted one elsewhere."""
    meas = {gr.side: gr for gr in measured}
    out = []
    for p in predicted:
        m = meas.get(p.side)
        if m is None:
            out.append(p)
            continue
        k = coverage[p.side][:, None]
        out.append(
            GroundReaction(
                p.side,
                np.where(k, m.force, p.force),
                np.where(k, m.cop, p.cop),
                np.where(k, m.free_moment, p.free_moment),
            )
        )
    return out


def _foot_wrench(points: ContactPoints, positions, forces, sel, floor_y):
    f = points.point_forces(forces[: points.n_actuators])[sel]
    p = positions[sel]
    total = f.sum(axis=0)
    moment = np.cross(p, f).sum(axis=0)  # about the world origin
    if total[1] <= 0.0:
        return total, np.full(3, np.nan), np.zeros(3)
    cop = (f[:, 1] @ p) / total[1]
    cop[1] = floor_y
    return total, cop, moment - np.cross(cop, total)


def predicted_reactions(prediction: GroundPrediction, contact_forces) -> list[GroundReaction]:
    """Per-foot ground reactions (world) of the actuators' forces (n, n_act) N: force, centre of pressure (the
    normal-force-weighted mean of the points, on the floor; NaN where the foot carries nothing) and the free moment
    about it, so that ``cop x force + free_moment`` is the feet's moment about the origin exactly."""
    names = prediction.points.names
    out = []
    for side in ("r", "l"):
        sel = np.array([nm.endswith(f"_{side}") for nm in names])
        n = len(prediction.positions)
        force, cop, free = np.zeros((n, 3)), np.full((n, 3), np.nan), np.zeros((n, 3))
        for k in range(n):
            force[k], cop[k], free[k] = _foot_wrench(
                prediction.points, prediction.positions[k], contact_forces[k], sel, prediction.floor_y
            )
        out.append(GroundReaction(side, force, cop, free))
    return out


def filters_reactions(cutoff_hz: float | None, rate: float, frames: int, order: int = DEFAULT_ORDER) -> bool:
    """Whether :func:`band_limited` filters ``frames`` frames at ``rate`` Hz with ``cutoff_hz`` Hz."""
    padding = 3 * (2 * ((order + 1) // 2) + 1)  # scipy's sosfiltfilt default for ``order``'s sections
    return cutoff_hz is not None and 0.0 < cutoff_hz < rate / 2.0 and frames > padding


def band_limited(
    reactions: list[GroundReaction],
    rate: float,
    cutoff_hz: float | None,
    floor_y: float,
    order: int = DEFAULT_ORDER,
    threshold_n: float = COP_THRESHOLD_N,
) -> list[GroundReaction]:
    """The predicted reactions filtered as the plates' are (:func:`tlem.io.prepare.prepare`): each foot's wrench
    (force N, moment about the world origin N·m) through the zero-lag Butterworth low-pass (``order``, ``cutoff_hz``
    Hz at the frames' ``rate`` Hz; None: unfiltered), its centre of pressure on the floor ``y = floor_y`` (m) and free
    moment recomputed (:func:`tlem.io.trial.cop_and_free_moment`). Where the filtered vertical force is at most
    ``threshold_n`` N the centre of pressure is NaN and the inverse dynamics applies nothing, as for the plates; the
    force and free moment are zero there too, so that the reactions reported are the ones applied.

    Why: the per-frame problem chooses the split between the feet and along each foot afresh in every frame, so in
    double support and where a foot's contacts turn on or off the reactions jump from one frame to the next (subject01:
    up to 35 %BW and 90 N·m of joint moment per 17 ms frame, the plates 15 %BW), faster than the motion they balance,
    whose coordinates are filtered at 6 Hz; the activation dynamics cannot follow such jumps (docs/decisions.md).
    Measured forces are filtered at the kinematics' cut-off for the same reason (Kristianslund et al. 2012, J Biomech
    45:666; the thesis filters markers and forces alike, Klein Horsman 2007 ch. 5.2.3).

    Left unfiltered (returned as given) where there is nothing to remove or too little to filter: a cut-off at or
    above the frames' Nyquist frequency, or fewer frames than the zero-lag filter's padding."""
    if not filters_reactions(cutoff_hz, rate, len(reactions[0].force) if reactions else 0, order):
        return list(reactions)
    out = []
    for gr in reactions:
        on = np.isfinite(gr.cop).all(axis=1)
        force = np.where(on[:, None], gr.force, 0.0)
        moment = np.where(on[:, None], np.cross(np.nan_to_num(gr.cop), force) + gr.free_moment, 0.0)
        force, moment = lowpass(force, rate, cutoff_hz, order), lowpass(moment, rate, cutoff_hz, order)
        cop, free = cop_and_free_moment(force, moment, np.zeros(3), np.array([0.0, 1.0, 0.0]), floor_y, threshold_n)
        applied = np.isfinite(cop).all(axis=1)[:, None]  # what the inverse dynamics applies (the filter rings)
        out.append(GroundReaction(gr.side, np.where(applied, force, 0.0), cop, np.where(applied, free, 0.0)))
    return out


def dynamics_with(model, dynamics: InverseDynamicsResult, reactions: list[GroundReaction]) -> InverseDynamicsResult:
    """The inverse dynamics of the same motion with other ground reactions (RNEA with them as external loads)."""
    pm = model.pin_model
    data = pm.createData()
    n = len(dynamics.q)
    tau = np.zeros((n, pm.nv))
    rf, rm = np.zeros((n, 3)), np.zeros((n, 3))
    externals = np.zeros((n, pm.njoints, 6))
    for k in range(n):
        pin.forwardKinematics(pm, data, dynamics.q[k])
        fext = ground_reaction_forces(model, data, list(reactions), k)
        tau[k] = pin.rnea(pm, data, dynamics.q[k], dynamics.v[k], dynamics.a[k], fext)
        rotation = data.oMi[1].rotation
        rf[k], rm[k] = rotation @ tau[k, :3], rotation @ tau[k, 3:6]
        externals[k] = [f.vector for f in fext]
    return dataclasses.replace(
        dynamics, tau=tau, residual_force=rf, residual_moment=rm, external=JointForces(externals)
    )


def _runs(mask):
    d = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0], strict=False))


def compare_with_plates(
    time,
    predicted: list[GroundReaction],
    measured: list[GroundReaction],
    weight: float,
    threshold_n: float = 20.0,
    min_frames: int = 5,
) -> list[dict]:
    """Per foot and measured stance (vertical force above ``threshold_n`` N for at least ``min_frames`` frames):
    r and RMS difference (%BW) of the vertical, anteroposterior (x) and mediolateral (z) forces, and the vertical
    peaks (%BW)."""
    pred = {gr.side: gr for gr in predicted}
    out = []
    for gr in measured:
        p = pred.get(gr.side)
        if p is None:
            continue
        for a, b in _runs(np.nan_to_num(gr.force[:, 1]) > threshold_n):
            if b - a < min_frames:
                continue
            row = {
                "side": gr.side,
                "start_s": float(time[a]),
                "end_s": float(time[b - 1]),
                "frames": int(b - a),
                "complete": bool(a > 0 and b < len(time)),
            }
            for axis, label in ((1, "vertical"), (0, "anteroposterior"), (2, "mediolateral")):
                m_, p_ = gr.force[a:b, axis], p.force[a:b, axis]
                row[f"{label}_r"] = float(np.corrcoef(m_, p_)[0, 1]) if np.std(m_) > 0 and np.std(p_) > 0 else None
                row[f"{label}_rms_bw"] = float(np.sqrt(np.mean((m_ - p_) ** 2)) / weight * 100)
            row["vertical_peak_bw"] = {
                "measured": float(gr.force[a:b, 1].max() / weight * 100),
                "predicted": float(p.force[a:b, 1].max() / weight * 100),
            }
            out.append(row)
    return out
