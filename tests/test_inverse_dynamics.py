"""Inverse dynamics: kinematic consistency, static equilibrium, gravity."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tlem.stages.inverse_dynamics import GroundReaction, coordinate_kinematics, inverse_dynamics


@pytest.fixture(scope="module")
def model():
    import tlem

    return tlem.load_model(mass=72.6, height=1.80)


def smooth_motion(model, n=200, rate=100.0):
    time = np.arange(n) / rate
    values = np.zeros((n, 21))
    w = 2 * np.pi * 0.9
    values[:, 0] = 1.2 * time
    values[:, 1] = model.neutral_pelvis_height + 0.02 * np.sin(2 * w * time)
    values[:, 3] = 0.05 * np.sin(w * time)
    values[:, 4] = 0.04 * np.sin(w * time + 0.3)
    values[:, 5] = 0.1 * np.sin(w * time + 0.6)
    for j in range(6, 21):
        values[:, j] = 0.2 * np.sin(w * time + j) + 0.25
    return time, values


def test_velocities_and_accelerations_are_consistent_with_q(model):
    time, values = smooth_motion(model)
    filtered, q, v, a = coordinate_kinematics(model, time, values, cutoff_hz=None)
    pm = model.pin_model
    dt = time[1] - time[0]
    for k in range(5, len(time) - 5, 17):
        fd_v = pin.difference(pm, q[k - 1], q[k + 1]) / (2 * dt)
        assert np.allclose(fd_v, v[k], atol=2e-3 * max(1, np.abs(v[k]).max()))
        fd_a = (v[k + 1] - v[k - 1]) / (2 * dt)
        assert np.allclose(fd_a, a[k], atol=2e-2 * max(1, np.abs(a[k]).max()))


def test_static_standing_is_balanced_by_body_weight_at_the_centre_of_mass(model):
    """Standing still with the feet's reactions summing to the weight under the centre of mass:
    the pelvis residuals vanish, and with no ground reaction they equal the weight."""
    n = 20
    time = np.arange(n) / 100.0
    values = np.tile(model.coordinates_of(model.neutral_configuration()), (n, 1))
    pm = model.pin_model
    data = pm.createData()
    com = pin.centerOfMass(pm, data, model.neutral_configuration())
    weight = model.mass * 9.81
    reactions = []
    for side, share in (("r", 0.4), ("l", 0.6)):
        force = np.tile([0.0, share * weight, 0.0], (n, 1))
        cop = np.tile([com[0], 0.0, com[2]], (n, 1))
        reactions.append(GroundReaction(side, force, cop, np.zeros((n, 3))))
    result = inverse_dynamics(model, time, values, reactions, cutoff_hz=None)
    assert np.abs(result.residual_force).max() < 1e-6
    assert np.abs(result.residual_moment).max() < 1e-6
    free = inverse_dynamics(model, time, values, [], cutoff_hz=None)
    assert np.allclose(free.residual_force[:, 1], weight, rtol=1e-9)
    # with the weight borne by the right foot only, the right hip carries the HAT+pelvis+left leg
    right_only = [GroundReaction("r", np.tile([0.0, weight, 0.0], (n, 1)), np.tile([com[0], 0, com[2]], (n, 1)),
                                 np.zeros((n, 3)))]
    one = inverse_dynamics(model, time, values, right_only, cutoff_hz=None)
    assert np.abs(one.residual_force).max() < 1e-6
    hip_add_r = model.coordinate_names.index("hip_adduction_r")
    assert one.tau[0, hip_add_r] < -20.0  # the abductors must hold the pelvis: an abduction moment


def test_moments_do_not_depend_on_where_a_pure_force_acts_along_its_line(model):
    time, values = smooth_motion(model, n=60)
    force = np.tile([30.0, 700.0, 10.0], (60, 1))
    cop1 = np.tile([0.2, 0.0, 0.1], (60, 1))
    cop2 = cop1 + force / np.linalg.norm(force[0]) * 0.05
    a = inverse_dynamics(model, time, values, [GroundReaction("r", force, cop1, np.zeros((60, 3)))])
    b = inverse_dynamics(model, time, values, [GroundReaction("r", force, cop2, np.zeros((60, 3)))])
    assert np.allclose(a.tau, b.tau, atol=1e-8)


def test_subject01_moments_follow_opensims_reference():
    """On the bundled walk tlem's chain (its scaling, IK and inverse dynamics) meets the inverse-dynamics page's
    criterion against OpenSim's reference moments (correlation > 0.9, RMS < 15 % of the reference's range;
    docs/validation/inverse_dynamics.md) at the coordinates the page finds met, hip rotation among them: the
    internal-rotation moment the muscles cannot balance in terminal stance (issue 18) is the one OpenSim asks."""
    from pathlib import Path

    from tlem.io.opensim import read_table
    from tlem.pipeline.gait import prepare_motion

    example = Path(__file__).resolve().parents[1] / "tlem" / "data" / "examples" / "opensim-subject01"
    motion = prepare_motion(example / "subject01_walk1.trc", static=example / "subject01_static.trc", mass=72.6,
                            height=1.80, time_range=(0.4, 1.6))
    ref = read_table(example / "reference" / "inverse_dynamics.sto")
    names = list(motion.model.coordinate_names)
    time, tau = motion.time, motion.dynamics.tau
    for side in "rl":
        for c in (f"hip_adduction_{side}", f"hip_rotation_{side}", f"knee_angle_{side}", f"ankle_angle_{side}"):
            inside = (ref.data[:, 0] >= time[0]) & (ref.data[:, 0] <= time[-1])
            expected = ref.column(f"{c}_moment")[inside] * (-1.0 if c.startswith("knee") else 1.0)
            ours = np.interp(ref.data[inside, 0], time, tau[:, names.index(c)])
            assert np.corrcoef(ours, expected)[0, 1] > 0.9, c
            assert np.sqrt(np.mean((ours - expected) ** 2)) < 0.15 * np.ptp(expected), c
