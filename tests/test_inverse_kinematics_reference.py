"""Inverse kinematics on subject01 against an independent reference: scipy's bounded least squares.

The reference fits the same weighted sum of squared marker distances with ``scipy.optimize.least_squares``
(trust-region reflective, bounds on the joint angles, its own finite-difference Jacobian) over
coordinates of its own (pelvis translation, the pelvis rotation as a rotation vector about the
tlem solution's, the joint angles), with the markers placed by Pinocchio's frame placements here,
not by the solver's code. The solver's stopping rule (``tolerance`` 1e-6) is judged against the
tolerance the issue asks: coordinates within 0.01 deg, marker RMS unchanged.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from scipy.optimize import least_squares

import tlem
from tlem.errors import TlemError
from tlem.io.prepare import prepare
from tlem.io.read import read_trial
from tlem.pipeline.settings import RunSettings
from tlem.stages.calibration import scale_model
from tlem.stages.inverse_kinematics import InverseKinematics

EXAMPLES = Path(tlem.__file__).parent / "data" / "examples" / "opensim-subject01"
FRAMES = (0, 30, 60, 90, 120, 150)


@pytest.fixture(scope="module")
def subject01():
    scaled = scale_model(read_trial(EXAMPLES / "subject01_static.trc"), 72.6, 1.80, "gait2392", time_range=(1.0, 2.0))
    walk = prepare(
        read_trial(EXAMPLES / "subject01_walk1.trc"), cutoff={"markers": RunSettings.marker_cutoff_hz, "forces": None}
    )
    names = [n for n in scaled.placement.names if n in walk.markers.names]
    placement = scaled.placement.subset(names)
    measured = np.stack([walk.markers[n] for n in names], axis=1)
    return scaled.model, placement, measured, walk.markers.time


def reference_fit(model, placement, frame, q_start, lower, upper):
    """The weighted least-squares fit of one frame by scipy, from ``q_start``; returns q."""
    pm = model.pin_model
    data = pm.createData()
    fids = [pm.getFrameId(b) for b in placement.bodies]
    present = np.all(np.isfinite(frame), axis=1)
    sw = np.sqrt(placement.weights)[present]
    r0 = pin.Quaternion(q_start[3:7]).normalized().toRotationMatrix()

    def configuration(x):
        q = np.empty(pm.nq)
        q[:3] = x[:3]
        q[3:7] = pin.Quaternion(r0 @ pin.exp3(x[3:6])).coeffs()
        q[7:] = x[6:]
        return q

    def residuals(x):
        pin.framesForwardKinematics(pm, data, configuration(x))
        p = np.array([data.oMf[f].act(c) for f, c in zip(fids, placement.positions, strict=False)])
        return ((p - frame)[present] * sw[:, None]).ravel()

    x0 = np.concatenate([q_start[:3], np.zeros(3), q_start[7:]])
    lo = np.concatenate([np.full(6, -np.inf), lower])
    hi = np.concatenate([np.full(6, np.inf), upper])
    fit = least_squares(
        residuals,
        np.clip(x0, lo, hi),
        bounds=(lo, hi),
        method="trf",
        jac="3-point",
        xtol=1e-15,
        ftol=1e-15,
        gtol=1e-15,
        max_nfev=2000,
    )
    return configuration(fit.x)


def test_subject01_coordinates_match_scipy_least_squares(subject01):
    model, placement, measured, time = subject01
    ik = InverseKinematics(model, placement, limit_margin=np.radians(RunSettings.ik_limit_margin_deg))
    result = ik.solve(measured, time)
    rng = np.random.default_rng(20)
    for i in FRAMES:
        # the reference starts 3 deg / 1 cm away from tlem's solution, inside the joint ranges
        start = result.q[i].copy()
        start[7:] = np.clip(start[7:] + np.radians(rng.uniform(-3, 3, 15)), ik.lower, ik.upper)
        start[:3] += rng.uniform(-0.01, 0.01, 3)
        q_ref = reference_fit(model, placement, measured[i], start, ik.lower, ik.upper)
        d = model.coordinates_of(result.q[i]) - model.coordinates_of(q_ref)
        assert np.degrees(np.max(np.abs(d[3:]))) < 0.01, (i, np.degrees(d[3:]).round(4))
        assert np.max(np.abs(d[:3])) < 1e-5  # m
        rms_ref = np.sqrt(np.mean(np.sum((ik.marker_positions(q_ref) - measured[i]) ** 2, axis=1)))
        assert result.rms[i] == pytest.approx(rms_ref, abs=1e-7)  # m: the marker RMS unchanged


def test_stopping_rule_agrees_with_a_tight_tolerance(subject01):
    # the default stop (estimated distance left < 1e-6) against steps run down to 1e-10, every frame
    model, placement, measured, time = subject01
    fast = InverseKinematics(model, placement).solve(measured, time)
    tight = InverseKinematics(model, placement, tolerance=1e-10, warm_start="previous").solve(measured, time)
    assert np.degrees(np.max(np.abs(fast.coordinates[:, 3:] - tight.coordinates[:, 3:]))) < 0.01
    assert np.max(np.abs(fast.rms - tight.rms)) < 1e-7
    assert np.mean(fast.iterations) < np.mean(tight.iterations)


def test_unknown_warm_start_is_a_clear_error(subject01):
    model, placement, _, _ = subject01
    with pytest.raises(TlemError, match="warm_start"):
        InverseKinematics(model, placement, warm_start="zero")


def test_a_negative_limit_margin_is_refused_in_degrees(subject01):
    """The margin is given in degrees (`tlem ik --limit-margin`, RunSettings.ik_limit_margin_deg): the refusal says
    the value in degrees, not the radians it is held in (it said -0.349... for -20)."""
    from tlem.errors import TlemError

    model, placement, _, _ = subject01
    with pytest.raises(TlemError, match=r"non-negative angle, not -20 deg$"):
        InverseKinematics(model, placement, limit_margin=np.radians(-20.0))
