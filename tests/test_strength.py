"""Maximal isometric moments (thesis ch. 4): consistency with the path module, signs, tendon option."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from muscles import MuscleData, compute_paths
from muscles.hill import N_PER_CM2, force_length, passive_force, pennation
from tlem.analyses.strength import strength_curve


@pytest.fixture(scope="module")
def model():
    import tlem

    return tlem.load_model()


def test_strength_equals_sum_of_r_times_force(model):
    """pos/neg moments equal sum(r F) over agonists, computed here from the path lengths (moment arms by
    central differences, r = -dL/dq, not the path layer's own) and the formulas."""
    angles = np.array([-10.0, 0.0, 30.0, 80.0])
    curve = strength_curve(model, "hip_flexion_r", angles, at={"knee_angle_r": 20.0}, sigma_n_cm2=30.0)
    mu = model.muscles
    params = mu.hill_parameters()
    column = model.coordinate_names.index("hip_flexion_r")
    mdata, data = MuscleData(mu.mmodel), model.pin_model.createData()
    for k, angle in enumerate(angles):
        q = model.configuration({"knee_angle_r": 20.0, "hip_flexion_r": angle}, degrees=True)
        compute_paths(mu.mmodel, mdata, model.pin_model, data, q)
        L = mdata.lengths.copy()
        h = 1e-5  # rad
        dv = np.zeros(model.pin_model.nv)
        dv[column] = h
        lp, lm = (mu.lengths(pin.integrate(model.pin_model, q, s * dv)) for s in (1.0, -1.0))
        r = -(lp - lm) / (2 * h)
        np.testing.assert_allclose(r, mdata.moment_arms[:, column], atol=1e-7)
        # Hill model written out: constant thickness, Gaussian f(l), passive exponential (thesis ch. 4 eq. 1-7)
        d0 = params.l_ce0 * np.sin(params.alpha0)
        proj = np.maximum(L - params.l_t, 1e-6 * params.l_ce0)  # documented floor: tendon longer than the path
        l_ce = np.sqrt(proj**2 + d0**2)
        cos_a = proj / l_ce
        fl = np.exp(-(((l_ce - params.l_ce0) / (0.5 * params.l_ce0)) ** 2))
        fmax = params.pcsa * 30.0 * N_PER_CM2
        active = fmax * fl * cos_a
        lmus0 = params.l_t + params.l_ce0 * np.cos(params.alpha0)
        fpe = np.where(L > lmus0, fmax / (np.e**4 - 1) * (np.exp(4 / 0.4 * (L - lmus0) / lmus0) - 1), 0.0)
        pos = r > 0
        # 1e-6: the central differences' error (1e-7 m in r) over moment arms of centimetres
        assert curve.pos_active[k] == pytest.approx((r * active)[pos].sum(), rel=1e-6)
        assert curve.pos_total[k] == pytest.approx((r * (active + fpe))[pos].sum(), rel=1e-6)
        assert curve.neg_total[k] == pytest.approx(-(r * (active + fpe))[~pos].sum(), rel=1e-6)
        # and the library's own helpers agree with the written-out formulas
        _, l_ce_lib, cos_lib = pennation(params, L)
        assert np.allclose(force_length(params, l_ce_lib) * cos_lib, fl * cos_a)
        assert np.allclose(passive_force(params, L, 30.0 * N_PER_CM2), fpe)


def test_vasti_only_extend_the_knee(model):
    curve = strength_curve(model, "knee_angle_r", np.array([30.0]), contributions_at=30.0)
    vasti = {k: v for k, v in curve.contributions.items() if k.startswith("vastus") and k.endswith("_r")}
    assert len(vasti) == 22  # vastus intermedius 6, lateralis 6 + 2, medialis 2 + 2 + 4
    assert all(r < 0 and active < 0 for r, active, _ in vasti.values())
    hamstrings = [v for k, v in curve.contributions.items() if k.startswith(("semitendinosus", "biceps_femoris"))]
    assert hamstrings and all(r > 0 for r, _, _ in hamstrings)
    plantar = strength_curve(model, "ankle_angle_r", np.array([0.0]), contributions_at=0.0)
    soleus = [v for k, v in plantar.contributions.items() if k.startswith("soleus") and k.endswith("_r")]
    assert len(soleus) == 6 and all(r < 0 for r, _, _ in soleus)


def test_tendon_lengthening_moves_knee_extension_peak_to_flexion(model):
    angles = np.arange(0.0, 121.0, 2.0)
    plain = strength_curve(model, "knee_angle_r", angles)
    longer = strength_curve(model, "knee_angle_r", angles, patellar=0.05)
    _, angle_plain = plain.peak("neg_active")
    _, angle_longer = longer.peak("neg_active")
    assert angle_longer > angle_plain + 20.0
    # the patellar lengthening touches only the quadriceps: ankle strength unchanged, and the
    # Achilles lengthening changes plantar flexion
    a = strength_curve(model, "ankle_angle_r", np.array([0.0]))
    b = strength_curve(model, "ankle_angle_r", np.array([0.0]), patellar=0.05)
    c = strength_curve(model, "ankle_angle_r", np.array([0.0]), achilles=0.05)
    assert a.neg_total[0] == pytest.approx(b.neg_total[0], rel=1e-12)
    assert abs(c.neg_total[0] - a.neg_total[0]) > 1.0


def test_cli_writes_csv_and_png(tmp_path):
    from tlem.cli import main

    out = tmp_path / "s"
    assert (
        main(["strength", "--coordinate", "knee_angle_r", "--step", "10", "--out", str(out), "--contributions", "30"])
        == 0
    )
    text = (out / "strength_knee_angle_r.csv").read_text().splitlines()
    header = [line for line in text if not line.startswith("#")][0]
    assert header == "knee_angle_r_deg,pos_active,pos_total,neg_active,neg_total"
    rows = np.array([[float(x) for x in ln.split(",")] for ln in [t for t in text if not t.startswith("#")][1:]])
    # the command's curve: the thesis's posture (hip 90 deg), its sigma 27 N/cm², the knee's range in 10 deg steps
    model = __import__("tlem").load_model()
    lo, hi = np.rad2deg(model.coordinates[model.coordinate_names.index("knee_angle_r")].range)
    np.testing.assert_allclose(rows[:, 0], np.arange(np.ceil(lo), hi + 1e-9, 10.0))
    curve = strength_curve(model, "knee_angle_r", rows[:, 0], at={"hip_flexion_r": 90.0}, sigma_n_cm2=27.0)
    np.testing.assert_allclose(
        rows[:, 1:], np.column_stack([curve.pos_active, curve.pos_total, curve.neg_active, curve.neg_total]), atol=5e-5
    )  # 4 decimals
    assert (rows[:, 1:] >= 0).all() and (rows[:, 2] >= rows[:, 1] - 1e-4).all()  # magnitudes; passive adds
    # the contributions at 30 deg sum to that row: extensors (r < 0) to neg, flexors to pos
    lines = [
        ln.split(",")
        for ln in (out / "contributions_knee_angle_r_30deg.csv").read_text().splitlines()
        if not ln.startswith("#")
    ][1:]
    arm, active = np.array([float(ln[1]) for ln in lines]), np.array([float(ln[2]) for ln in lines])
    at30 = rows[rows[:, 0] == 30.0][0]
    tol = 0.5e-3 * len(lines) + 0.5e-4  # each contribution to 3 decimals, the curve to 4
    assert -active[arm < 0].sum() == pytest.approx(at30[3], abs=tol)
    assert active[arm > 0].sum() == pytest.approx(at30[1], abs=tol)
    assert (out / "strength.png").stat().st_size > 10000
    assert (
        main(["strength", "--coordinate", "knee_angle_r", "--tendon-lengthening", "femoral=0.05", "--out", str(out)])
        == 2
    )


@pytest.mark.parametrize(
    "option, value, units",
    [
        ("--step", "0", "degrees"),
        ("--step", "-2", "degrees"),
        ("--step", "nan", "degrees"),
        ("--step", "inf", "degrees"),
        ("--sigma", "nan", "N/cm²"),
        ("--sigma", "0", "N/cm²"),
    ],
)
def test_a_step_or_tension_that_is_not_a_positive_number_is_an_option_error(tmp_path, capsys, option, value, units):
    """`--step 0` gave numpy's "Maximum allowed size exceeded" traceback, -2 "argmax of an empty sequence", nan
    "arange: cannot compute length"; `--sigma nan` passed its `<= 0` check. Now argparse's one line, status 2."""
    from tlem.cli import main

    out = tmp_path / "st"
    with pytest.raises(SystemExit) as stop:
        main(["strength", "--coordinate", "knee_angle_r", option, value, "--out", str(out)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"argument {option}: must be a positive finite number of {units}, got {value!r}" in err
    assert not out.exists()


def test_a_trunk_coordinate_has_its_own_directions(tmp_path, capsys):
    """`tlem strength --coordinate lumbar_extension` was a KeyError traceback (the words of a coordinate's directions
    were looked up with its last two letters cut, a side it does not have). The trunk's directions follow the
    skeleton's axes: lumbar_extension positive moves the trunk's long axis backwards (extension)."""
    import pinocchio as pin

    import tlem
    from tlem.analyses.strength import direction_words
    from tlem.cli import main

    model = tlem.load_model()
    pm = model.pin_model
    data = pm.createData()
    q = pin.neutral(pm)
    q[pm.joints[pm.getJointId("lumbar_extension")].idx_q] = 0.2
    pin.forwardKinematics(pm, data, q)
    assert (data.oMi[pm.getJointId("lumbar_rotation")].rotation @ [0.0, 1.0, 0.0])[0] < -0.1  # upwards -> backwards
    assert direction_words("lumbar_extension") == ("extension", "flexion")
    assert direction_words("knee_angle_r") == direction_words("knee_angle_l") == ("flexion", "extension")
    out = tmp_path / "trunk"
    assert main(["strength", "--coordinate", "lumbar_extension", "--step", "30", "--out", str(out)]) == 0
    header = (out / "strength_lumbar_extension.csv").read_text().splitlines()[0]
    assert "(extension / flexion = pos / neg)" in header
    assert "lumbar_extension   extension" in capsys.readouterr().out
