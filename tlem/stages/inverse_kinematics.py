"""Marker registration and inverse kinematics (weighted least squares over all 21 DOF).

A model marker is a point fixed in a body frame (a scaled TLEM 2.0 landmark plus an offset, or a
cluster marker registered from the static trial). For every frame, inverse kinematics finds

    q* = argmin_q  sum_i w_i |p_i(q) - m_i|^2 + sum_j w_j (q_j - v_j)^2,      lower <= q_joint <= upper,

over the markers i measured in that frame (missing ones, NaN, are left out of that frame) and the
coordinate tasks j (a joint coordinate q_j, rad, pulled toward a value v_j with weight w_j: OpenSim's
``IKCoordinateTask``; OpenSim's IK minimises the same sum, marker errors in m and coordinate errors in
rad, "How Inverse Kinematics Works", OpenSim documentation), with
p_i(q) = t_b(q) + R_b(q) c_i the model marker (m, world frame, y up) on body b at c_i (body frame)
and m_i the measured marker (m, model frame of :func:`tlem.io.prepare.prepare`).

Method: Levenberg-Marquardt (Gauss-Newton with adaptive damping) on the configuration manifold,
q <- integrate(q, dq), with the analytic marker Jacobian from Pinocchio's joint Jacobians: one
``computeJointJacobians`` gives ``data.J``, every joint's motion (v_o, w) in world axes at the world
origin, so a marker at p on a body moves with dp/dt = sum over the joints supporting the body of
(v_o - [p]_x w) v, computed for all markers at once (no per-marker or per-body Jacobian call). A
frame stops when the distance left to its solution, estimated from the rate of successive steps,
is below ``tolerance`` (see ``_solve_frame``). Joint limits (``pin_model.lower/upperPositionLimit``)
are respected by an active set: a joint at a bound whose step points outward is held for that step,
and every step is projected (clamped) onto the box. Each frame is warm-started from the previous
two solutions extrapolated at constant velocity (``warm_start="previous"``: the previous one); the first frame
(and any frame whose warm start ends with a large residual) starts from the pelvis pose fitted to
the pelvis markers (Kabsch/Horn least-squares rigid fit) with the joints at zero.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from tlem.errors import TlemError
from tlem.model.markersets import MarkerPlacement
from tlem.stages import coordinates_import
from tlem.stages.ik_markers import placement_for_trial, register, reweighted, rotation_from_first_deg, segment_rotations  # noqa: F401  (re-exported: the IK's API)
from tlem.stages.usable_frames import MIN_MARKERS, describe_times


@dataclass
class IKResult:
    """Inverse-kinematics result of a trial.

    Attributes
    ----------
    time: (n,) s.
    q: (n, nq) configurations.
    coordinates: (n, 21) OpenSim-style coordinates (m, rad) in ``coordinate_names`` order.
    coordinate_names: the 21 names.
    marker_names: the markers used.
    residuals: (n, m) m, distance model marker - measured marker; NaN where the marker is missing.
    rms, max: (n,) m, RMS and largest residual over the markers present in the frame.
    iterations: (n,) solver iterations per frame.
    markers_used: (n,) markers present per frame.
    """

    time: np.ndarray
    q: np.ndarray
    coordinates: np.ndarray
    coordinate_names: tuple[str, ...]
    marker_names: tuple[str, ...]
    residuals: np.ndarray
    rms: np.ndarray
    max: np.ndarray
    iterations: np.ndarray
    markers_used: np.ndarray
    settings: dict = field(default_factory=dict)


def _solve_spd(h: np.ndarray, g: np.ndarray) -> np.ndarray:
    """h^-1 g for the damped Gauss-Newton matrix h (symmetric positive definite): LAPACK's Cholesky
    solve ``dposv`` directly (4 us for 21 DOF against 15 us for ``np.linalg.solve``'s wrapper),
    ``np.linalg.solve`` should h not be positive definite numerically."""
    _, x, info = lapack.dposv(h, g)
    return x if info == 0 else np.linalg.solve(h, g)


def kabsch(local: np.ndarray, world: np.ndarray, weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Rigid transform (R, t) minimising sum w |R local + t - world|^2 (Horn 1987; Kabsch 1976).

    scipy's ``Rotation.align_vectors`` gives the same rotation to rounding (``tests/test_ik.py``), but
    that rounding moves the IK's first-frame start and so its converged angles by ~1e-9: this SVD is
    kept so that the restructured package reproduces earlier results bit for bit.
    """
    w = np.ones(len(local)) if weights is None else np.asarray(weights, float)
    w = w / w.sum()
    cl, cw = w @ local, w @ world
    h = (local - cl).T @ ((world - cw) * w[:, None])
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    rot = vt.T @ np.diag([1.0, 1.0, d]) @ u.T
    return rot, cw - rot @ cl


class InverseKinematics:
    """Weighted least-squares marker fit for a :class:`tlem.model.skeleton.TlemModel` (see module doc).

    Parameters
    ----------
    model: the (scaled) model.
    placement: the model markers.
    tolerance: rad or m; a frame stops when the estimated distance left to its solution (largest
        component) is below it. The default 1e-6 keeps subject01's coordinates within 4e-4 deg of a
        fit to 1e-10 (``scripts/bench_ik.py``).
    max_iterations: per frame (the first frame gets four times as many).
    jacobian: ``"analytic"`` (frame Jacobians) or ``"finite-difference"`` (central differences
        of the marker positions on the manifold; a slow reference).
    restart_residual: m; a warm-started frame whose RMS residual ends above it is solved again
        from the pelvis-marker initial guess and the better solution kept.
    locked: joint coordinates held at a value (rad), e.g. ``{"subtalar_angle_r": 0.0}``.
    limit_margin: rad added on both sides of every joint range (default 0: the model's limits).
    coordinate_tasks: ``{joint coordinate: (weight, value)}``, value in rad: a constant, or a pair
        ``(time (k,), values (k,))`` interpolated at each fitted frame's time.
    warm_start: ``"extrapolated"`` (from the previous two frames at constant velocity) or
        ``"previous"`` (the previous frame's solution).
    """

    def __init__(
        self,
        model,
        placement: MarkerPlacement,
        *,
        tolerance: float = 1e-6,
        max_iterations: int = 30,
        jacobian: str = "analytic",
        restart_residual: float = 0.03,
        locked: dict[str, float] | None = None,
        limit_margin: float = 0.0,
        coordinate_tasks: dict | None = None,
        warm_start: str = "extrapolated",
    ):
        if jacobian not in ("analytic", "finite-difference"):
            raise TlemError(f"jacobian must be 'analytic' or 'finite-difference', not {jacobian!r}")
        if warm_start not in ("extrapolated", "previous"):
            raise TlemError(f"warm_start must be 'extrapolated' or 'previous', not {warm_start!r}")
        if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
            raise TlemError(f"max_iterations must be a whole number of at least 1, not {max_iterations!r}")
        self.warm_start = warm_start
        self.model = model
        self.pm = model.pin_model
        self.data = self.pm.createData()
        self.placement = placement
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.jacobian_kind = jacobian
        self.restart_residual = restart_residual
        bodies = sorted(set(placement.bodies), key=placement.bodies.index)
        for b in bodies:
            if not self.pm.existFrame(b):
                raise TlemError(f"the model has no body {b!r}")
        self.frame_ids = [self.pm.getFrameId(b) for b in bodies]
        self.marker_frame = np.array([bodies.index(b) for b in placement.bodies])
        self.support = np.zeros((len(bodies), self.pm.nv))  # 1 where velocity v_c moves the body
        for b, f in enumerate(self.frame_ids):
            for jid in self.pm.supports[self.pm.frames[f].parentJoint][1:]:
                joint = self.pm.joints[jid]
                self.support[b, joint.idx_v : joint.idx_v + joint.nv] = 1.0
        self.local = np.asarray(placement.positions, float)
        self.weights = np.asarray(placement.weights, float)
        if not (np.isfinite(limit_margin) and limit_margin >= 0):
            raise TlemError(f"the limit margin must be a non-negative angle, not {np.degrees(limit_margin):g} deg")
        self.limit_margin = float(limit_margin)
        self.lower = self.pm.lowerPositionLimit[7:].copy() - limit_margin
        self.upper = self.pm.upperPositionLimit[7:].copy() + limit_margin
        self.pelvis_markers = np.array([b == "pelvis" for b in placement.bodies])
        self.locked = dict(locked or {})
        self.free = np.ones(self.pm.nv, bool)
        self.locked_q = {}
        for name, value in self.locked.items():
            if name not in model.coordinate_names[6:]:
                raise TlemError(
                    f"only joint coordinates can be locked, not {name!r}; joints: "
                    f"{', '.join(model.coordinate_names[6:])}"
                )
            j = model.coordinate_names.index(name)
            lo, hi = self.lower[j - 6], self.upper[j - 6]
            if not lo - 1e-12 <= value <= hi + 1e-12:
                raise TlemError(
                    f"{name} locked at {np.degrees(value):.1f} deg, outside its range "
                    f"{np.degrees(lo):.1f} .. {np.degrees(hi):.1f} deg"
                )
            self.free[j] = False
            self.locked_q[j + 1] = float(value)  # q index of a revolute joint = v index + 1
        self.task_names, self.task_v, self.task_w, self.task_targets = [], [], [], []
        for name, (weight, value) in (coordinate_tasks or {}).items():
            if name not in model.coordinate_names[6:]:
                raise TlemError(
                    f"coordinate tasks are for joint coordinates only, not {name!r}; joints: "
                    f"{', '.join(model.coordinate_names[6:])}"
                )
            if not (np.isfinite(weight) and weight >= 0):
                raise TlemError(f"the weight of the coordinate task {name} must be a number >= 0, not {weight}")
            self.task_names.append(name)
            self.task_v.append(model.coordinate_names.index(name))
            self.task_w.append(float(weight))
            self.task_targets.append(value)
        self.task_v = np.array(self.task_v, int)
        self.task_w = np.array(self.task_w, float)

    # ------------------------------------------------------------------ kinematics
    def _placements(self, q: np.ndarray, jacobians: bool) -> np.ndarray:
        """(bodies, 4, 4) homogeneous placements of the marker bodies; with ``jacobians`` also
        ``data.J``, the joint Jacobians in world axes (one ``computeJointJacobians``)."""
        if jacobians:
            pin.computeJointJacobians(self.pm, self.data, q)
        else:
            pin.forwardKinematics(self.pm, self.data, q)
        pin.updateFramePlacements(self.pm, self.data)
        return np.array([self.data.oMf[f].homogeneous for f in self.frame_ids])

    def _positions(self, h: np.ndarray, markers: np.ndarray | slice = slice(None)) -> np.ndarray:
        k = self.marker_frame[markers]
        return h[k, :3, 3] + np.einsum("mij,mj->mi", h[k, :3, :3], self.local[markers])

    def _point_jacobian(self, p: np.ndarray, markers: np.ndarray | slice = slice(None)) -> np.ndarray:
        """(m, 3, nv) Jacobian of world points p (m, 3) fixed to the markers' bodies, from ``data.J``.

        ``data.J``'s columns are the joints' motions in world axes at the world origin, (v_o, w): a
        point p of a body supported by the joint moves with v_o + w x p = v_o - [p]_x w; the joints
        that do not support the body (``support``) contribute nothing.
        """
        return self._weighted_jacobian(p, self.support[self.marker_frame[markers]])

    def _weighted_jacobian(self, p: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """(m, 3, nv): each point's Jacobian rows times ``scale`` (m, nv) (support, times sqrt(w)).

        The rows are [I, -[p]_x] data.J, all points in one (3m, 6) x (6, nv) product: for 30 markers
        7.7 us, against 10.5 us for a batched ``skew(p) @ w`` and 17.6 us for the cross products
        written out (one core, 15 Dec 2026).
        """
        m = len(p)
        left = np.zeros((m, 3, 6))
        left[:, (0, 1, 2), (0, 1, 2)] = 1.0
        left[:, 0, 4], left[:, 0, 5] = p[:, 2], -p[:, 1]
        left[:, 1, 3], left[:, 1, 5] = -p[:, 2], p[:, 0]
        left[:, 2, 3], left[:, 2, 4] = p[:, 1], -p[:, 0]
        out = (left.reshape(3 * m, 6) @ self.data.J).reshape(m, 3, -1)
        out *= scale[:, None, :]
        return out

    def marker_positions(self, q: np.ndarray) -> np.ndarray:
        """(m, 3) m, the model markers in the world frame at configuration q."""
        return self._positions(self._placements(q, False))

    def marker_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Model markers (m, 3) and their Jacobian (m, 3, nv) w.r.t. the velocity v (world axes)."""
        if self.jacobian_kind == "finite-difference":
            return self.marker_positions(q), self._fd_jacobian(q)
        p = self._positions(self._placements(q, True))
        return p, self._point_jacobian(p)

    def _fd_jacobian(self, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
        nv = self.pm.nv
        out = np.empty((len(self.local), 3, nv))
        for j in range(nv):
            dv = np.zeros(nv)
            dv[j] = h
            plus = self.marker_positions(pin.integrate(self.pm, q, dv))
            minus = self.marker_positions(pin.integrate(self.pm, q, -dv))
            out[:, :, j] = (plus - minus) / (2 * h)
        return out

    # ------------------------------------------------------------------ initial guess
    def initial_guess(self, measured: np.ndarray) -> np.ndarray:
        """q with the pelvis fitted rigidly to the measured pelvis markers, joints at zero.

        Needs three pelvis markers; otherwise the pelvis is put upright (model orientation) at
        the centroid offset of the markers present.
        """
        q = self.model.neutral_configuration()
        for k, value in self.locked_q.items():
            q[k] = value
        present = np.all(np.isfinite(measured), axis=1)
        sel = present & self.pelvis_markers
        if sel.sum() >= 3:
            rot, t = kabsch(self.local[sel], measured[sel], self.weights[sel])
            q[:3] = t
            q[3:7] = pin.Quaternion(rot).coeffs()
        elif present.any():
            model_pos = self.marker_positions(q)
            q[:3] += np.mean(measured[present] - model_pos[present], axis=0)
        return q

    # ------------------------------------------------------------------ solver
    def task_values(self, time: np.ndarray) -> np.ndarray:
        """(n, tasks) rad: every coordinate task's target at the frame times (constant or interpolated)."""
        out = np.zeros((len(time), len(self.task_v)))
        for k, value in enumerate(self.task_targets):
            if isinstance(value, tuple):
                out[:, k] = np.interp(time, np.asarray(value[0], float), np.asarray(value[1], float))
            else:
                out[:, k] = float(value)
        return out

    def _task_cost(self, q: np.ndarray, targets: np.ndarray) -> float:
        d = q[self.task_v + 1] - targets  # q index of a revolute joint = v index + 1
        return float(self.task_w @ (d * d))

    def solve_frame(
        self,
        measured: np.ndarray,
        q0: np.ndarray | None = None,
        max_iterations: int | None = None,
        targets: np.ndarray | None = None,
    ) -> tuple[np.ndarray, int]:
        """Fit one frame: ``measured`` (m, 3) m with NaN rows for missing markers; ``targets`` the
        coordinate tasks' values (rad; default: their constants, or their first value).

        Returns the configuration and the number of iterations.
        """
        q, it, _, _ = self._solve_frame(measured, q0, max_iterations, targets)
        return q, it

    def _evaluate(self, q: np.ndarray, markers: np.ndarray) -> np.ndarray:
        """Positions (k, 3) m of the markers ``markers`` at q; leaves ``data.J`` at q for the Jacobian."""
        return self._positions(self._placements(q, self.jacobian_kind == "analytic"), markers)

    def _normal_equations(
        self, q: np.ndarray, pos: np.ndarray, err: np.ndarray, markers: np.ndarray, sw: np.ndarray, targets: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Newton's J^T W J (nv, nv) and J^T W e (nv,) at q (``data.J`` from ``_evaluate(q)``)."""
        if self.jacobian_kind == "analytic":  # rows sqrt(w_i) dp_i/dv
            jw = self._weighted_jacobian(pos, self.support[self.marker_frame[markers]] * sw[:, None])
        else:
            jw = self._fd_jacobian(q)[markers] * sw[:, None, None]
        jw = jw.reshape(-1, self.pm.nv)
        a = jw.T @ jw
        g = jw.T @ (err * sw[:, None]).ravel()
        if self.task_v.size:  # rows sqrt(w_j) e_j of the coordinate tasks: w_j on the diagonal
            a[self.task_v, self.task_v] += self.task_w
            g[self.task_v] += self.task_w * (q[self.task_v + 1] - targets)
        return a, g

    def _solve_frame(self, measured, q0, max_iterations, targets):
        """:meth:`solve_frame`, also returning the markers' residual distances (m,) m (NaN if missing)
        and their RMS (m)."""
        if targets is None:
            targets = self.task_values(np.zeros(1))[0]
        present = np.all(np.isfinite(measured), axis=1)
        if present.sum() < 3:
            raise TlemError(
                f"only {int(present.sum())} markers present in the frame; inverse kinematics needs 3 or more"
            )
        q = self.initial_guess(measured) if q0 is None else np.array(q0, float)
        q[7:] = np.clip(q[7:], self.lower, self.upper)
        for k, value in self.locked_q.items():
            q[k] = value
        max_iterations = max_iterations or self.max_iterations
        markers = np.flatnonzero(present)
        w = self.weights[markers]
        sw = np.sqrt(w)
        target = measured[markers]
        nv = self.pm.nv
        diagonal = np.arange(nv)
        lam = 1e-6
        pos = self._evaluate(q, markers)
        err = pos - target
        cost = float(w @ np.einsum("ij,ij->i", err, err)) + self._task_cost(q, targets)
        previous_step, previous_rho = np.inf, 0.0
        it = 0
        for it in range(1, max_iterations + 1):
            a, g = self._normal_equations(q, pos, err, markers, sw, targets)
            free = self.free.copy()
            at_low = q[7:] <= self.lower + 1e-12
            at_up = q[7:] >= self.upper - 1e-12
            bounded = at_low.any() or at_up.any()
            accepted = False
            for _ in range(12):  # damping increases until the cost decreases
                for _ in range(3):  # active set of the joint limits
                    if free.all():
                        h = a.copy()
                        h[diagonal, diagonal] += lam * (np.diag(a) + 1e-9)
                        dq = -_solve_spd(h, g)
                    else:
                        af = a[np.ix_(free, free)]
                        h = af + lam * (np.diag(np.diag(af)) + 1e-9 * np.eye(free.sum()))
                        dq = np.zeros(nv)
                        dq[free] = -_solve_spd(h, g[free])
                    if not bounded:
                        break
                    outward = np.zeros(nv, bool)
                    outward[6:] = (at_low & (dq[6:] < 0)) | (at_up & (dq[6:] > 0))
                    if not outward.any():
                        break
                    free &= ~outward
                q_new = pin.integrate(self.pm, q, dq)
                q_new[7:] = np.clip(q_new[7:], self.lower, self.upper)
                pos_new = self._evaluate(q_new, markers)
                err_new = pos_new - target
                cost_new = float(w @ np.einsum("ij,ij->i", err_new, err_new)) + self._task_cost(q_new, targets)
                if cost_new <= cost * (1 + 1e-12) + 1e-30:
                    accepted = True
                    break
                lam *= 10.0
            if not accepted:  # data.J is at the rejected q_new now; err is still q's
                break
            step = float(np.max(np.abs(dq)))
            q, pos, err = q_new, pos_new, err_new
            decrease = cost - cost_new
            cost = cost_new
            lam = max(lam / 10.0, 1e-9)
            # stopping rule: on a fit with residuals Gauss-Newton converges linearly, at the rate rho of
            # successive steps, so the distance left to the solution is about step rho / (1 - rho). The
            # first steps converge faster (the stiff directions) than the last (a soft one, e.g. lumbar
            # rotation), so rho is the larger of the last two ratios; before there are two, the step
            # itself stands for the distance left, and while steps grow it is unbounded.
            rho, previous_rho = max(step / previous_step, previous_rho), step / previous_step
            previous_step = step
            left = step if it <= 2 else (step * rho / (1.0 - rho) if rho < 1.0 else np.inf)
            if left < self.tolerance or decrease <= 1e-16 * max(cost, 1e-30) and step < 1e-7:
                break
        squared = np.einsum("ij,ij->i", err, err)
        residuals = np.full(len(measured), np.nan)
        residuals[markers] = np.sqrt(squared)
        return q, it, residuals, float(np.sqrt(squared.mean()))

    def solve(
        self, measured: np.ndarray, time: np.ndarray | None = None, q0: np.ndarray | None = None, progress=None
    ) -> IKResult:
        """Fit every frame of ``measured`` (n, m, 3) m (NaN = missing), warm-started frame to frame.

        ``progress``: optional callable ``progress(i, n)`` called after each frame.
        """
        measured = np.asarray(measured, float)
        n, m, _ = measured.shape
        if m != len(self.local):
            raise TlemError(f"measured markers have {m} columns, the placement {len(self.local)}")
        time = np.arange(n, dtype=float) if time is None else np.asarray(time, float)
        count = np.sum(np.all(np.isfinite(measured), axis=2), axis=1)
        if np.any(count < MIN_MARKERS):
            bad = count < MIN_MARKERS
            raise TlemError(
                f"{int(bad.sum())} of {n} frames have fewer than {MIN_MARKERS} of the {m} fitted markers "
                f"(at {describe_times(time, bad)}); inverse kinematics needs {MIN_MARKERS} or more in every "
                f"frame it fits (see usable_span)"
            )
        targets = self.task_values(time)
        qs = np.zeros((n, self.pm.nq))
        res = np.full((n, m), np.nan)
        iters = np.zeros(n, int)
        q, before = q0, None
        for i in range(n):
            frame = measured[i]
            if q is None:
                q, it, r, rms = self._solve_frame(frame, None, 4 * self.max_iterations, targets[i])
            else:
                start = q
                if self.warm_start == "extrapolated" and before is not None:  # constant velocity
                    start = pin.integrate(self.pm, q, pin.difference(self.pm, before, q))
                q, it, r, rms = self._solve_frame(frame, start, None, targets[i])
            if rms > self.restart_residual:
                q2, it2, r2, rms2 = self._solve_frame(frame, None, 4 * self.max_iterations, targets[i])
                it += it2
                if rms2 < rms:
                    q, r = q2, r2
            qs[i], res[i], iters[i] = q, r, it
            before = qs[i - 1] if i else q0
            if progress is not None:
                progress(i + 1, n)
        coords = np.array([self.model.coordinates_of(x) for x in qs])
        at_limits = {}
        for j, name in enumerate(self.model.coordinate_names[6:]):
            k = int(np.sum((qs[:, 7 + j] <= self.lower[j] + 1e-9) | (qs[:, 7 + j] >= self.upper[j] - 1e-9)))
            if k:
                at_limits[name] = k
        with np.errstate(invalid="ignore"):  # every frame has 3 markers or more (checked above)
            rms = np.sqrt(np.nanmean(res**2, axis=1))
            mx = np.nanmax(res, axis=1)
        return IKResult(
            time,
            qs,
            coords,
            tuple(self.model.coordinate_names),
            tuple(self.placement.names),
            res,
            rms,
            mx,
            iters,
            np.sum(np.isfinite(res), axis=1),
            {
                "method": "Levenberg-Marquardt on the configuration manifold",
                "jacobian": self.jacobian_kind,
                "tolerance": self.tolerance,
                "max_iterations": self.max_iterations,
                "warm_start": self.warm_start,
                "restart_residual_m": self.restart_residual,
                "joint_limits": "active set + projection",
                "locked_deg": {k: float(np.degrees(v)) for k, v in self.locked.items()},
                # rounded back to the degrees it was given in (15, not 14.999999999999998)
                "limit_margin_deg": round(float(np.degrees(self.limit_margin)), 9),
                "coordinate_tasks": {
                    nm: {
                        "weight": float(wt),
                        "target_deg": ("from file" if isinstance(v, tuple) else float(np.degrees(v))),
                    }
                    for nm, wt, v in zip(self.task_names, self.task_w, self.task_targets, strict=False)
                },
                "at_limits": at_limits,
            },
        )


# ---------------------------------------------------------------------------------------------


def ik_report(
    result: IKResult,
    trial,
    placement: MarkerPlacement,
    left_out: dict,
    flag_mm: float,
    model_path: str,
    markerset: str | None,
    elapsed_s: float,
) -> dict:
    """Plain-data summary of an IK run: residuals, flagged frames, markers, settings."""
    flagged = np.flatnonzero(result.rms * 1000 > flag_mm)
    with warnings.catch_warnings():  # a marker missing in every frame: NaN residuals, reported as frames_missing
        warnings.simplefilter("ignore", RuntimeWarning)
        per_marker = {
            n: {
                "weight": float(placement.weights[placement.names.index(n)]),
                "rms_mm": float(1000 * np.sqrt(np.nanmean(result.residuals[:, k] ** 2))),
                "max_mm": float(1000 * np.nanmax(result.residuals[:, k])),
                "frames_missing": int(np.sum(~np.isfinite(result.residuals[:, k]))),
            }
            for k, n in enumerate(result.marker_names)
        }
    return {
        "trial": str(trial.path),
        "model": model_path,
        "markerset": markerset or "the model's marker placement",
        "frames": int(len(result.time)),
        "time_s": [float(result.time[0]), float(result.time[-1])],
        "rms_mm": {"median": float(1000 * np.median(result.rms)), "max": float(1000 * np.max(result.rms))},
        "max_marker_residual_mm": float(1000 * np.max(result.max)),
        "flag_threshold_mm": flag_mm,
        "flagged_frames": [{"time_s": float(result.time[i]), "rms_mm": float(1000 * result.rms[i])} for i in flagged],
        "per_marker": per_marker,
        "markers_used": list(placement.names),
        "markers_not_used": left_out,
        "iterations": {"mean": float(np.mean(result.iterations)), "max": int(np.max(result.iterations))},
        "frames_per_second": float(len(result.time) / elapsed_s) if elapsed_s > 0 else None,
        "settings": result.settings,
        "prepare": trial.metadata.get("prepare"),
        "coordinates_at_limits": _at_limits(result),
    }


def _at_limits(result: IKResult) -> dict:
    return result.settings.get("at_limits", {})


def read_coordinates(path, model) -> tuple[np.ndarray, np.ndarray]:
    """Time (n,) and the 21 coordinates (n, 21; m, rad) of a ``.mot``/``.sto``, converted to tlem's
    conventions (:func:`tlem.stages.coordinates_import.read_coordinates`, which also says what it did)."""
    time, values, _ = coordinates_import.read_coordinates(path, model)
    return time, values
