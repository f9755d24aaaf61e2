"""Contact actuators against a floor plane: ground reactions predicted inside the load sharing.

A set of points, each fixed on a Pinocchio frame, pushes on a floor plane (a point ``p0`` and a unit normal ``n``,
world coordinates). Each point carries ``1 + n_edges`` unilateral actuators (forces >= 0, N), as AnyBody's
``GRFPrediction`` contact does (``AnyBody/GRF-prediction``, ``ContactSurfaceDistanceAndVelocityDepLinPush.any``: one
"muscle" along the normal and, per friction direction, a push and a pull along ``n ± mu t``):

- the normal actuator pushes along ``n``;
- edge k pushes along ``e_k = n + mu (cos th_k t1 + sin th_k t2)``, ``th_k = 2 pi k / n_edges``: an edge of the
  friction cone. Any non-negative combination of these lies inside the cone ``|f_t| <= mu f_n`` (the linearised,
  inscribed pyramid), so friction never exceeds Coulomb's limit; with 4 edges the tangential capacity is ``mu f_n``
  along t1 and t2 and ``mu f_n / sqrt 2`` diagonally, with 8 edges ``mu f_n cos(pi / 8)`` at worst.

Each actuator's force is bounded by ``phi(height, speed) * strength``, ``phi = phi_h * phi_v``, 1 near the floor and
slow, 0 above a height or a speed, linear in between (AnyBody's default ``FUNC_PROFILE_LINEAR``; thresholds in
:class:`ContactSettings`). The cost of an actuator in the load sharing is quadratic in its activation
``F / (phi strength)``, scaled so that its marginal cost at full strength is one cost unit per newton, the same as
the average muscle's at full isometric force under the sharing's normalisation (``muscles.sharing``, kappa):
``J = strength / 2 (F / (phi strength))²`` -> ``h = 1 / (phi² strength)``, ``g = 0``. As phi falls, the cost of the
point rises (AnyBody: the strength S of its contact "muscles" is the smoothed strength, and its criterion acts on
F / S).

The generalised force of a world force ``f`` at a point is ``J_p^T f`` with ``J_p`` the point's linear Jacobian
(world-aligned, 3 x nv): the actuators' columns (one row per actuator, ``(n_act, nv)``, N·m or N per newton) enter
the load sharing's equilibrium exactly as the muscles' moment arms do: ``sum_i r_ij F_i + sum_c a_cj F_c + r_j = M_j``
with ``M`` the inverse dynamics' generalised forces without external loads. On a floating base the six root
equations (``tau = 0`` physically) are then balanced by the contact forces instead of residuals.

``muscles/`` knows no particular model: the points, frames and floor are the caller's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

__all__ = ["ContactSettings", "ContactPoints", "ContactFrame", "strength_factor", "with_contacts"]

#: Default friction coefficient: AnyBody ``FootPlateConditionalContact.any``, ``Settings.FrictionCoefficient = 0.5``
#: (AnyBody/GRF-prediction, commit 0ab8290).
FRICTION_MU = 0.5
#: Strength of each contact actuator, N: AnyBody ``FootPlateConditionalContact.any``, ``Settings.Strength = 200``.
STRENGTH_N = 200.0
#: AnyBody ``Settings.LimitDistHigh = 0.04`` m; the linear profile (``FUNC_PROFILE_LINEAR``,
#: ``ContactSurfaceDistanceAndVelocityDepLinPush.any``) is full up to ``SecondControlHeightRatio = 0.8`` of it and zero
#: from ``FirstControlHeightRatio = 1.0``: full below 0.032 m, zero above 0.04 m.
HEIGHT_ZERO_M = 0.04
HEIGHT_FULL_M = 0.8 * HEIGHT_ZERO_M
#: AnyBody ``Settings.LimitDistLow = -0.10`` m: a point deeper than this below the floor has no strength.
DEPTH_ZERO_M = 0.10
#: AnyBody ``Settings.LimitVelHigh = 0.8`` m/s; the linear profile is full up to ``SecondControlVelRatio = 0.15`` of it
#: (0.12 m/s) and zero from ``FirstControlVelRatio = 1.0`` (0.8 m/s). AnyBody measures the norm of the point's whole
#: velocity relative to the floor (``vnorm(LinS.Vel)``).
SPEED_ZERO_MPS = 0.8
SPEED_FULL_MPS = 0.15 * SPEED_ZERO_MPS


@dataclass(frozen=True)
class ContactSettings:
    """Parameters of the contact actuators (SI units; defaults AnyBody's, see the module constants).

    Parameters
    ----------
    mu : float
        Static friction coefficient of the linearised cone.
    n_edges : int
        Edges of the linearised cone (4 or 8; any >= 3 works).
    strength : float
        Maximal force of each actuator at full strength factor, N (a point's normal capacity is
        ``(1 + n_edges) strength``).
    height_full, height_zero : float
        Heights above the floor (m, along the normal) below which the strength is full and above which it is zero.
    depth_zero : float
        Depth below the floor (m, > 0) beyond which the strength is zero (a point far under the floor is an error of
        the floor, not a contact).
    speed_full, speed_zero : float
        Point speeds (m/s) below which the strength is full and above which it is zero.
    speed : {"total", "tangential"}
        The speed measured: the point's whole velocity (AnyBody's ``vnorm(LinS.Vel)``) or only its part along the
        floor.
    """

    mu: float = FRICTION_MU
    n_edges: int = 4
    strength: float = STRENGTH_N
    height_full: float = HEIGHT_FULL_M
    height_zero: float = HEIGHT_ZERO_M
    depth_zero: float = DEPTH_ZERO_M
    speed_full: float = SPEED_FULL_MPS
    speed_zero: float = SPEED_ZERO_MPS
    speed: str = "total"

    def __post_init__(self):
        if not (math.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"mu must be finite and >= 0, got {self.mu!r}")
        if int(self.n_edges) != self.n_edges or self.n_edges < 3:
            raise ValueError(f"n_edges must be an integer >= 3, got {self.n_edges!r}")
        if not (math.isfinite(self.strength) and self.strength > 0):
            raise ValueError(f"strength must be finite and > 0 N, got {self.strength!r}")
        if not (
            0 <= self.height_full < self.height_zero and 0 <= self.speed_full < self.speed_zero and self.depth_zero > 0
        ):
            raise ValueError("need 0 <= height_full < height_zero, 0 <= speed_full < speed_zero, depth_zero > 0")
        if self.speed not in ("total", "tangential"):
            raise ValueError(f"speed must be 'total' or 'tangential', got {self.speed!r}")

    @property
    def actuators_per_point(self) -> int:
        return 1 + int(self.n_edges)


def _ramp(x, full, zero):
    """1 for x <= full, 0 for x >= zero, linear in between (any shape)."""
    return np.clip((zero - np.asarray(x, float)) / (zero - full), 0.0, 1.0)


def strength_factor(height, speed, settings: ContactSettings | None = None) -> np.ndarray:
    """Strength factor phi in [0, 1] of contact points (any shape; heights m above the floor, speeds m/s).

    ``phi = phi_h(height) phi_v(speed)``, each 1 within its full threshold, 0 beyond its zero threshold, linear in
    between; 0 below ``-depth_zero`` and wherever an input is not finite.
    """
    st = settings or ContactSettings()
    h = np.asarray(height, float)
    v = np.asarray(speed, float)
    phi = _ramp(h, st.height_full, st.height_zero) * _ramp(v, st.speed_full, st.speed_zero)
    phi = np.where(h < -st.depth_zero, 0.0, phi)
    return np.where(np.isfinite(h) & np.isfinite(v), phi, 0.0)


@dataclass
class ContactFrame:
    """The contact actuators of one frame (n points, k = 1 + n_edges actuators per point, n_act = n k).

    Attributes
    ----------
    positions, velocities : ndarray (n, 3)
        World positions (m) and velocities (m/s) of the points.
    heights : ndarray (n,)
        Height above the floor along its normal, m.
    speeds : ndarray (n,)
        The measured speed relative to the floor (``ContactSettings.speed``), m/s.
    factors : ndarray (n,)
        Strength factor phi.
    directions : ndarray (n_act, 3)
        World direction of each actuator's force per newton (normal component 1).
    columns : ndarray (n_act, nv)
        Generalised force per newton of each actuator, ``J_p^T direction`` (N·m or N per N).
    lower, upper : ndarray (n_act,)
        Force bounds, N (0 and ``phi strength``).
    h, g : ndarray (n_act,)
        Quadratic and linear cost per actuator in the load sharing's cost units (module docstring).
    """

    positions: np.ndarray
    velocities: np.ndarray
    heights: np.ndarray
    speeds: np.ndarray
    factors: np.ndarray
    directions: np.ndarray
    columns: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    h: np.ndarray
    g: np.ndarray
    point_of_actuator: np.ndarray

    def point_forces(self, x) -> np.ndarray:
        """World force (N, (n, 3)) of each point from the actuators' forces ``x`` (N, (n_act,))."""
        x = np.asarray(x, float)
        f = x[:, None] * self.directions
        out = np.zeros((self.positions.shape[0], 3))
        np.add.at(out, self.point_of_actuator, f)
        return out

    def generalised_force(self, x) -> np.ndarray:
        """Generalised force (nv,) of the actuators' forces ``x`` (N): ``columns^T x``."""
        return np.asarray(x, float) @ self.columns


class ContactPoints:
    """Contact points on a Pinocchio model against one floor plane.

    Parameters
    ----------
    model : pinocchio.Model
    frames : sequence of str or int
        The frame (name or id) each point is fixed on.
    positions : array_like (n, 3)
        Each point's position in its frame, m.
    floor_point : array_like (3,)
        A point of the floor plane, world, m.
    floor_normal : array_like (3,)
        The floor's upward normal, world (normalised here).
    settings : ContactSettings, optional
    names : sequence of str, optional
        Names of the points (for reports).
    floor_velocity : array_like (3,), optional
        Velocity of the floor's surface, world, m/s (a treadmill's belt; default at rest): the points' speeds are
        measured relative to it, as AnyBody measures them relative to its plate frame.
    """

    def __init__(
        self,
        model,
        frames,
        positions,
        floor_point,
        floor_normal,
        settings: ContactSettings | None = None,
        names=None,
        floor_velocity=(0.0, 0.0, 0.0),
    ):
        self.model = model
        self.settings = settings or ContactSettings()
        fids = [model.getFrameId(f) if isinstance(f, str) else int(f) for f in frames]
        for f, fid in zip(frames, fids, strict=False):
            if not 0 <= fid < model.nframes:
                raise ValueError(f"no frame {f!r} in the model")
        pos = np.asarray(positions, float).reshape(-1, 3)
        if pos.shape[0] != len(fids):
            raise ValueError(f"{len(fids)} frames but {pos.shape[0]} positions")
        self.n = pos.shape[0]
        self.names = tuple(names) if names is not None else tuple(f"contact_{i}" for i in range(self.n))
        # each point in its parent joint's frame: one Jacobian per joint serves all its points
        self.joints = np.array([model.frames[fid].parentJoint for fid in fids], dtype=np.intp)
        self.local = np.array([model.frames[fid].placement.act(p) for fid, p in zip(fids, pos, strict=False)]).reshape(
            -1, 3
        )
        n = np.asarray(floor_normal, float)
        norm = float(np.linalg.norm(n))
        if not (np.isfinite(n).all() and norm > 0):
            raise ValueError("floor_normal must be a finite nonzero vector")
        self.normal = n / norm
        self.floor_point = np.asarray(floor_point, float).reshape(3)
        self.floor_velocity = np.asarray(floor_velocity, float).reshape(3)
        # tangent basis t1, t2 with (t1, t2, n) right-handed
        a = np.array([1.0, 0.0, 0.0]) if abs(self.normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        t1 = a - (a @ self.normal) * self.normal
        self.t1 = t1 / np.linalg.norm(t1)
        self.t2 = np.cross(self.normal, self.t1)
        st = self.settings
        th = 2.0 * np.pi * np.arange(int(st.n_edges)) / int(st.n_edges)
        edges = self.normal + st.mu * (np.cos(th)[:, None] * self.t1 + np.sin(th)[:, None] * self.t2)
        self.unit_directions = np.vstack([self.normal, edges])  # (k, 3)
        self.k = self.unit_directions.shape[0]
        self.n_actuators = self.n * self.k
        self.point_of_actuator = np.repeat(np.arange(self.n), self.k)
        self.directions = np.tile(self.unit_directions, (self.n, 1))  # (n_act, 3), every frame's
        self._joints_used = np.unique(self.joints)
        self.actuator_names = tuple(
            f"{nm}_{'normal' if j == 0 else f'edge{j - 1}'}" for nm in self.names for j in range(self.k)
        )

    def point_forces(self, x) -> np.ndarray:
        """World force (N, (n, 3)) of each point from the actuators' forces ``x`` (N, (n_act,)), in any frame (the
        actuators' directions do not change): :meth:`ContactFrame.point_forces` without the frame."""
        x = np.asarray(x, float)
        f = x[:, None] * self.directions
        out = np.zeros((self.n, 3))
        np.add.at(out, self.point_of_actuator, f)
        return out

    def kinematics(self, data, q, v):
        """World positions (n, 3), velocities (n, 3) and linear Jacobians (n, 3, nv) of the points.

        Runs ``forwardKinematics`` and ``computeJointJacobians`` on ``data`` at (q, v).
        """
        model = self.model
        q = np.asarray(q, float)
        v = np.asarray(v, float)
        pin.forwardKinematics(model, data, q, v)
        pin.computeJointJacobians(model, data, q)
        nv = model.nv
        R = np.empty((self.n, 3, 3))
        t = np.empty((self.n, 3))
        J6 = np.empty((self.n, 6, nv))
        vel6 = np.empty((self.n, 6))
        for j in self._joints_used:
            sel = self.joints == j
            M = data.oMi[int(j)]
            R[sel] = M.rotation
            t[sel] = M.translation
            J6[sel] = pin.getJointJacobian(model, data, int(j), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            vel6[sel] = pin.getVelocity(model, data, int(j), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
        r = np.einsum("nij,nj->ni", R, self.local)  # joint origin -> point, world
        pos = t + r
        # linear velocity of the point: v_o + w x r = v_o - r x w;  J_p = J_lin - [r]x J_ang
        vel = vel6[:, :3] - _cross_rows(r, vel6[:, 3:, None])[:, :, 0]
        Jp = J6[:, :3] - _cross_rows(r, J6[:, 3:])
        return pos, vel, Jp

    def frame(self, data, q, v) -> ContactFrame:
        """The contact actuators at (q, v): geometry, strength factors, columns, bounds and costs."""
        st = self.settings
        pos, vel, Jp = self.kinematics(data, q, v)
        heights = (pos - self.floor_point) @ self.normal
        rel = vel - self.floor_velocity
        if st.speed == "total":
            speeds = np.linalg.norm(rel, axis=1)
        else:
            speeds = np.linalg.norm(rel - np.outer(rel @ self.normal, self.normal), axis=1)
        phi = strength_factor(heights, speeds, st)
        # columns: for point p and direction d, J_p^T d  -> (n, k, nv)
        cols = np.einsum("kc,ncv->nkv", self.unit_directions, Jp).reshape(self.n_actuators, -1)
        phi_a = np.repeat(phi, self.k)
        upper = phi_a * st.strength
        # J = S/2 (F/(phi S))^2 -> h = 1/(phi^2 S); phi floored where the actuator cannot act (upper = 0)
        h = 1.0 / (np.maximum(phi_a, 1e-3) ** 2 * st.strength)
        return ContactFrame(
            pos,
            vel,
            heights,
            speeds,
            phi,
            self.directions.copy(),
            cols,
            np.zeros(self.n_actuators),
            upper,
            h,
            np.zeros(self.n_actuators),
            self.point_of_actuator,
        )

    def trial(self, data, Q, V) -> list[ContactFrame]:
        """:meth:`frame` for every row of Q (nf, nq) and V (nf, nv), all held at once (~57 kB a frame for 46 points
        on 21 velocities): for a short trial; a long one asks for a frame's at a time (:meth:`frame`)."""
        return [self.frame(data, q, v) for q, v in zip(np.asarray(Q, float), np.asarray(V, float), strict=False)]


def _cross_rows(r, J):
    """r (n, 3) x J (n, 3, m) along axis 1 -> (n, 3, m), by components: np.cross (its axis moves and checks) was a
    third of a frame's contact rows."""
    rx, ry, rz = r[:, 0, None], r[:, 1, None], r[:, 2, None]
    return np.stack([ry * J[:, 2] - rz * J[:, 1], rz * J[:, 0] - rx * J[:, 2], rx * J[:, 1] - ry * J[:, 0]], axis=1)


def with_contacts(frame: ContactFrame, coords, R=None, h=None, g=None, lo=None, up=None):
    """The load sharing's per-frame data with the contact actuators appended after the muscles.

    Parameters
    ----------
    frame : ContactFrame
    coords : array_like of int (n_coord,)
        Velocity indices of the balanced coordinates (the QP's equations), in the order of ``R``'s columns.
    R : array_like (n_el, n_coord), optional
        Muscles' moment arms, m (None: no muscles).
    h, g, lo, up : array_like (n_el,), optional
        Muscles' quadratic and linear costs and force bounds.

    Returns
    -------
    R, h, g, lo, up : ndarray
        ``(n_el + n_act, n_coord)`` and ``(n_el + n_act,)``: the rows of the contact actuators are
        ``frame.columns[:, coords]``; :class:`muscles.qp.ComponentQP` solves them as it solves muscles.
    """
    c = np.asarray(coords, dtype=np.intp)
    Rc = frame.columns[:, c]
    if R is None:
        return Rc, frame.h.copy(), frame.g.copy(), frame.lower.copy(), frame.upper.copy()
    return (
        np.vstack([np.asarray(R, float), Rc]),
        np.concatenate([h, frame.h]),
        np.concatenate([g, frame.g]),
        np.concatenate([lo, frame.lower]),
        np.concatenate([up, frame.upper]),
    )
