"""Scenarios (tlem.analyses.scenario_file, tlem.analyses.scenarios, tlem.pipeline.scenarios,
tlem.output.scenarios): weakness, tendon transfer, baseline = plain run, file validation, CLI.

One prepared Motion and one scenario run (baseline + two scenarios) are shared by the tests of this
module (module-scoped fixtures): the load sharing is solved once per run, not once per test.
"""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace
from importlib import resources
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from muscles import MuscleData, MuscleElement, MuscleModel, PathPoint, compute_paths
from tlem.analyses.scenario_file import MRC_FRACTION, load_scenarios, shipped_scenarios
from tlem.analyses.scenarios import apply_scenario, direction_angles
from tlem.analyses.strength import strength_curve
from tlem.cli import main
from tlem.errors import TlemError
from tlem.pipeline.gait import prepare_motion, run_gait
from tlem.pipeline.scenarios import run_scenarios
from tlem.pipeline.settings import RunSettings

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "tlem" / "data" / "examples" / "opensim-subject01"
TRIAL, STATIC = EXAMPLE / "subject01_walk1.trc", EXAMPLE / "subject01_static.trc"
WINDOW = (0.6, 1.4)  # one right stance


def fast_settings():
    return RunSettings(bounds="ido", criterion="activation")


@pytest.fixture(scope="module")
def motion():
    return prepare_motion(TRIAL, static=STATIC, mass=72.6, height=1.80, settings=fast_settings(), time_range=WINDOW)


def scenario_file(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return load_scenarios(path)


@pytest.fixture(scope="module")
def run(motion, tmp_path_factory):
    """The baseline and two scenarios on ``motion``: gluteus maximus at half strength (both sides), and
    the right gluteus medius removed (F_max factor 0)."""
    f = scenario_file(
        tmp_path_factory.mktemp("scenarios"),
        """
        [[scenario]]
        name = "weak"
        [[scenario.change]]
        type = "strength"
        muscles = ["gluteus_maximus"]
        factor = 0.5

        [[scenario]]
        name = "no_gmed"
        [[scenario.change]]
        type = "strength"
        muscles = ["gluteus_medius_r"]
        factor = 0
        """,
    )
    return run_scenarios(motion, f, fast_settings(), progress=lambda s: None)


def balanced_arms(muscles, motion, settings):
    cols = [motion.model.coordinate_names.index(c) for c in settings.balanced]
    return np.stack([muscles.kinematics(q)[2][:, cols] for q in motion.dynamics.q]), cols


def test_zero_strength_gives_zero_force_equilibrium_and_others_take_the_load(motion, run):
    # run_scenarios: apply_scenario, solve_muscles with the changed muscles, fill_removed
    settings = fast_settings()
    a = run.applied["no_gmed"]
    gmed = [n for n in a.full_names if n.startswith("gluteus_medius") and n.endswith("_r")]
    assert len(gmed) == 12 and set(a.removed) == set(gmed)
    assert len(a.muscles.names) == len(a.full_names) - 12  # left out of the load sharing
    base = run.baseline
    r = run.results["no_gmed"]
    assert list(r.muscle_forces.columns) == list(base.muscle_forces.columns)
    assert np.all(r.muscle_forces[gmed].to_numpy() == 0.0)
    assert base.muscle_forces[gmed].to_numpy().sum(axis=1).max() > 300  # it did work in the baseline
    # equilibrium, computed here from the scenario's own paths: sum r F + reserve = measured moment
    arms, cols = balanced_arms(a.muscles, motion, settings)
    forces = r.muscle_forces[list(a.muscles.names)].to_numpy()
    capsule = np.stack(
        [
            motion.model.ligaments.kinematics(q)[2][:, cols].T @ f
            for q, f in zip(motion.dynamics.q, r.ligament_forces.to_numpy(), strict=False)
        ]
    )  # hip capsule, on by default
    tau = np.einsum("kij,ki->kj", arms, forces) + capsule + r.reserves.to_numpy()
    np.testing.assert_allclose(tau, motion.dynamics.tau[:, cols], atol=1e-5)
    assert r.summary["equilibrium_check_max_Nm"] < 1e-5
    # the other right-leg abductors produce more abduction moment where the baseline used gluteus medius
    j = settings.balanced.index("hip_adduction_r")
    arms_base, _ = balanced_arms(motion.model.muscles, motion, settings)
    others = [i for i, n in enumerate(a.full_names) if n.endswith("_r") and n not in gmed]
    abd_base = -np.einsum("ki,ki->k", np.minimum(arms_base[:, others, j], 0), base.muscle_forces.to_numpy()[:, others])
    abd_scen = -np.einsum("ki,ki->k", np.minimum(arms_base[:, others, j], 0), r.muscle_forces.to_numpy()[:, others])
    gmed_moment = -np.einsum(
        "ki,ki->k", arms_base[:, [a.full_names.index(n) for n in gmed], j], base.muscle_forces[gmed].to_numpy()
    )
    busy = gmed_moment > 10.0
    assert busy.sum() > 10
    assert np.all(abd_scen[busy] > abd_base[busy])
    reserve_increase = np.abs(r.reserves.to_numpy()[:, j]) - np.abs(base.reserves.to_numpy()[:, j])
    assert np.median((abd_scen - abd_base)[busy] / gmed_moment[busy]) > 0.5
    assert np.median(reserve_increase[busy] / gmed_moment[busy]) < 0.5


def test_mrc_grade_scales_fmax_of_the_named_group_only(motion, tmp_path):
    f = scenario_file(
        tmp_path,
        """
        [[scenario]]
        name = "weak"
        [[scenario.change]]
        type = "strength"
        muscles = ["gluteus_minimus"]
        mrc = 2
        [[scenario.change]]
        type = "tendon"
        muscles = ["soleus_l"]
        change_m = 0.02
        """,
    )
    a = apply_scenario(motion.model, f.scenarios[0], fast_settings(), f.path)
    p0 = motion.model.muscles.hill_parameters()
    groups = np.array(motion.model.muscles.mmodel.tags["group"])
    sides = np.array(motion.model.muscles.mmodel.tags["side"])
    minimus = groups == "gluteus_minimus"
    assert MRC_FRACTION[2] == 0.4 and minimus.sum() == 12
    np.testing.assert_array_equal(a.hill_parameters.pcsa[minimus], 0.4 * p0.pcsa[minimus])
    np.testing.assert_array_equal(a.hill_parameters.pcsa[~minimus], p0.pcsa[~minimus])
    soleus_l = (groups == "soleus") & (sides == "l")
    np.testing.assert_allclose(a.hill_parameters.l_t[soleus_l], p0.l_t[soleus_l] + 0.02)
    np.testing.assert_array_equal(a.hill_parameters.l_t[~soleus_l], p0.l_t[~soleus_l])


def test_transfer_changes_moment_arms_as_the_path_module_computes_them(motion, tmp_path):
    model = motion.model
    f = scenario_file(
        tmp_path,
        """
        [[scenario]]
        name = "t"
        [[scenario.change]]
        type = "transfer"
        muscles = ["iliacus_lateralis_1_r"]
        insertion = { segment = "femur", landmark = "greater_trochanter" }
        via = [{ element = "gluteus_medius_posterior_2", point = "origin" }]
        wrap = "remove"
        """,
    )
    a = apply_scenario(model, f.scenarios[0], fast_settings(), f.path)
    name = "iliacus_lateralis_1_r"
    i = a.muscles.names.index(name)
    old = model.muscles.mmodel.elements[i]
    gm = model.muscles.mmodel.elements[model.muscles.names.index("gluteus_medius_posterior_2_r")]
    gt = model.dataset.landmarks["femur"]["greater_trochanter"]
    # the expected element, built by hand from the landmark and the other muscle's origin
    expected = MuscleElement(
        name,
        (old.points[0], PathPoint(gm.points[0].frame, gm.points[0].position), PathPoint("femur_r", gt)),
        None,
        old.parameters,
        old.tags,
    )
    single = MuscleModel(model.pin_model, [expected], (), model.muscles.mmodel.driven_frames)
    sdata, data = MuscleData(single), model.pin_model.createData()
    for k in range(0, motion.time.size, 7):
        q = motion.dynamics.q[k]
        arms_new = a.muscles.kinematics(q)[2]
        arms_old = model.muscles.kinematics(q)[2]
        compute_paths(single, sdata, model.pin_model, data, q)
        np.testing.assert_allclose(arms_new[i], sdata.moment_arms[0], rtol=0, atol=1e-12)
        others = np.arange(len(a.muscles.names)) != i
        np.testing.assert_array_equal(arms_new[others], arms_old[others])
    # and it is a different muscle now: abductor instead of adductor/flexor at neutral
    q0 = model.neutral_configuration()
    j = model.coordinate_names.index("hip_adduction_r")
    before, after = model.muscles.kinematics(q0)[2][i, j], a.muscles.kinematics(q0)[2][i, j]
    # to the greater trochanter over the posterior gluteus medius' origin: more than 2 cm of abduction moment arm,
    # and at least 1 cm more than the iliacus element had (-1.8 cm over AnyBody's anterior iliac via point)
    assert after < -0.02 and after < before - 0.01, (before, after)
    # moment arm = -dL/dq by central differences of the new path's length
    v = np.zeros(model.pin_model.nv)
    v[j] = 1.0  # tangent direction of hip_adduction_r (moment-arm columns = coordinates = velocity indices)

    h = 1e-6
    lp = a.muscles.lengths(pin.integrate(model.pin_model, q0, h * v))[i]
    lm = a.muscles.lengths(pin.integrate(model.pin_model, q0, -h * v))[i]
    assert abs(lp - lm) > 1e-8
    np.testing.assert_allclose(a.muscles.kinematics(q0)[2][i, j], -(lp - lm) / (2 * h), atol=1e-6)


def test_baseline_of_a_scenario_run_equals_a_plain_gait_run(run):
    plain = run_gait(
        TRIAL, static=STATIC, mass=72.6, height=1.80, settings=fast_settings(), time_range=WINDOW, progress=False
    )
    for table in ("muscle_forces", "contact_forces", "reserves", "moments", "coordinates"):
        np.testing.assert_allclose(
            getattr(run.baseline, table).to_numpy(),
            getattr(plain, table).to_numpy(),
            rtol=1e-10,
            atol=1e-9,
            err_msg=table,
        )
    assert not np.allclose(run.results["weak"].muscle_forces.to_numpy(), plain.muscle_forces.to_numpy())
    m = run.metrics["baseline"]["contact"]["hip_r"]
    assert m["peak_bw"] == pytest.approx(plain.contact_forces["hip_r_bw"].max())


def test_strength_curves_of_the_coordinates_the_changed_muscles_act_on(run):
    hips = [f"hip_{j}_{s}" for s in "rl" for j in ("flexion", "adduction", "rotation")]
    assert list(run.strength) == hips  # gluteus maximus (both sides) and medius (right): hip moment arms only
    assert all(list(curves) == ["baseline", "weak", "no_gmed"] for curves in run.strength.values())
    extension = {name: cv.peak("neg_active")[0] for name, cv in run.strength["hip_flexion_r"].items()}
    assert extension["weak"] < extension["baseline"]  # half the gluteus maximus: a weaker hip extension


def test_direction_angles():
    t = np.tan(np.deg2rad(16.0))
    f = np.array([[0.1, -1.0, t], [0.0, -2.0, 0.0]])
    a = direction_angles(f, "r")
    np.testing.assert_allclose(a["frontal"], [16.0, 0.0])
    np.testing.assert_allclose(a["sagittal"], [np.rad2deg(np.arctan(0.1)), 0.0])
    np.testing.assert_allclose(a["transverse"][0], np.rad2deg(np.arctan2(0.1, t)))
    left = direction_angles(f * np.array([1, 1, -1]), "l")  # mirrored force on the left femur
    for plane in a:
        np.testing.assert_allclose(left[plane], a[plane])


def test_strength_curve_with_changed_parameters(tlem_model):
    mu = tlem_model.muscles
    p = mu.hill_parameters()
    angles = np.array([-20.0, 0.0, 20.0])
    base = strength_curve(tlem_model, "hip_adduction_r", angles)
    half = strength_curve(
        tlem_model, "hip_adduction_r", angles, muscles=mu, hill_parameters=replace(p, pcsa=p.pcsa * 0.5)
    )
    np.testing.assert_allclose(half.pos_active, 0.5 * base.pos_active, rtol=1e-12)
    np.testing.assert_allclose(half.neg_active, 0.5 * base.neg_active, rtol=1e-12)
    with pytest.raises(ValueError):
        strength_curve(tlem_model, "hip_adduction_r", angles, hill_parameters=p.take(np.arange(10)))


@pytest.mark.parametrize(
    "text, words",
    [
        (
            "[[scenario]]\nname='a'\n[[scenario.change]]\ntype='strength'\nmuscles=['soleus']\nmrc=7\n",
            ["scenario[0].change[0].mrc", "[0, 5]"],
        ),
        (
            "[[scenario]]\nname='a'\n[[scenario.change]]\ntype='strenght'\nmuscles=['soleus']\n",
            ["scenario[0].change[0].type"],
        ),
        (
            "[[scenario]]\nname='a'\n[[scenario.change]]\ntype='strength'\nmuscles=['soleus']\nmrc=2\nfactor=0.3\n",
            ["exactly one of mrc"],
        ),
        (
            "[[scenario]]\nname='a'\ncolour='red'\n[[scenario.change]]\ntype='tendon'\nmuscles=['soleus']\nchange_m=0.01\n",
            ["scenario[0]", "colour"],
        ),
        ("[[scenario]]\nname='a'\n[[scenario.change]]\ntype='tendon'\nmuscles=['soleus']\n", ["change_m", "missing"]),
        ("[[scenario]]\nname='a'\n[[scenario.change]]\ntype='transfer'\nmuscles=['iliacus']\n", ["origin, insertion"]),
        (
            "[[scenario]]\nname='a'\n[[scenario.change]]\ntype='transfer'\nmuscles=['iliacus']\ninsertion={segment='femur'}\n",
            ["insertion", "landmark or position"],
        ),
        ("title='x'\n", ["scenario", "missing"]),
        ("[[scenario\n", ["not valid TOML"]),
        (
            "mrc_fractions=[0,0.1,0.2,0.3,0.4,1]\n[[scenario]]\nname='a'\n[[scenario.change]]\ntype='strength'\nmuscles='soleus'\nmrc=1\n",
            ["mrc_source"],
        ),
    ],
)
def test_bad_files_name_the_file_and_the_key(tmp_path, text, words):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(TlemError) as error:
        load_scenarios(path)
    message = str(error.value)
    assert str(path) in message
    for w in words:
        assert w in message


@pytest.mark.parametrize(
    "change, words",
    [
        (
            "type='strength'\nmuscles=['gluteus_maximal']\nfactor=0.5",
            ["gluteus_maximal", "names no element", "did you mean gluteus_maximus"],
        ),
        (
            "type='transfer'\nmuscles=['iliacus']\ninsertion={segment='femur', landmark='trochanter'}",
            ["landmark", "greater_trochanter"],
        ),
        ("type='tendon'\nmuscles=['popliteus']\nchange_m=-0.2", ["shorter than 0"]),
    ],
)
def test_bad_changes_fail_when_applied(tlem_model, tmp_path, change, words):
    f = scenario_file(tmp_path, "[[scenario]]\nname='a'\n[[scenario.change]]\n" + change + "\n")
    with pytest.raises(TlemError) as error:
        apply_scenario(tlem_model, f.scenarios[0], RunSettings(), f.path)
    for w in words:
        assert w in str(error.value)


def test_shipped_examples_load_and_apply(tlem_model):
    """Each shipped scenario does what its file says to the elements it names, and nothing to the others:
    MRC grade g scales F_max (the PCSA) by g/5 (grade 0 leaves the element out, thesis ch. 6.2.4); the
    transfer moves every iliacus and psoas element's insertion to TLEM 2.0's greater-trochanter landmark."""
    shipped = shipped_scenarios()
    assert {"weak_hip_abductors", "posterior_iliopsoas_transfer"} <= set(shipped)
    mu = tlem_model.muscles
    names = list(mu.names)
    base = mu.hill_parameters()
    trochanter = tlem_model.dataset.landmarks["femur"]["greater_trochanter"]
    for name in shipped:
        f = load_scenarios(name)
        for s in f.scenarios:
            a = apply_scenario(tlem_model, s, RunSettings(), f.path)
            expected_factor, moved = {}, set()
            for change in s.changes:
                members = {
                    n for g in change.muscles for side in "rl" for n in (names[i] for i in mu.select(f"{g}_{side}"))
                }
                if change.kind == "strength":
                    expected_factor.update({n: change.values["mrc"] / 5.0 for n in members})
                elif change.kind == "transfer":
                    moved |= members
            assert set(a.changed) == set(expected_factor) | moved, s.name
            assert set(a.removed) == {n for n, k in expected_factor.items() if k == 0.0}
            kept = list(a.muscles.names)
            ratio = a.hill_parameters.pcsa / base.pcsa[[names.index(n) for n in kept]]
            np.testing.assert_allclose(ratio, [expected_factor.get(n, 1.0) for n in kept], rtol=1e-12)
            assert set(a.transfers) == moved
            mm = a.muscles.mmodel
            for n in moved:
                at = a.transfers[n]["insertion"]
                side = n[-1]
                assert at["frame"] == f"femur_{side}"
                np.testing.assert_allclose(at["position_m"], trochanter * (1, 1, 1 if side == "r" else -1), atol=1e-5)
                e = kept.index(n)
                last = mm.element_point_start[e + 1] - 1
                # in the Pinocchio body, whose origin is the hip centre (TLEM's femur frame has its own origin)
                hip = tlem_model.joint_centres()[f"hip_{side}"][f"femur_{side}"]
                np.testing.assert_allclose(mm.point_local[last], np.asarray(at["position_m"]) - hip, atol=1e-5)


def test_cli_list_and_run(tmp_path, capsys):
    assert main(["scenario", "list"]) == 0
    listed = capsys.readouterr().out
    assert "weak_hip_abductors" in listed and "posterior_iliopsoas_transfer" in listed
    path = tmp_path / "s.toml"
    path.write_text(
        "[[scenario]]\nname='weak'\n[[scenario.change]]\ntype='strength'\nmuscles=['gluteus_medius']\nmrc=2\n"
    )
    out = tmp_path / "out"
    status = main(
        [
            "scenario",
            "run",
            str(path),
            "--trial",
            str(TRIAL),
            "--static",
            str(STATIC),
            "--mass",
            "72.6",
            "--height",
            "1.8",
            "--time",
            "0.6:0.8",
            "--bounds",
            "ido",
            "--criterion",
            "activation",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    text = capsys.readouterr().out
    assert "[1/2] baseline" in text and "[2/2] weak" in text
    assert "(1 scenario + baseline)" in text  # issue 28: no "1 scenarios"
    # the window 0.6-0.8 s holds no complete cycle: the peak per cycle is "–", the window's maximum labelled
    assert "hip peak r/l –/– %BW per complete gait cycle on the plates (maximum over the window" in text
    for f in (
        "report.md",
        "comparison.json",
        "contact_forces.png",
        "reserves.png",
        "strength_curves.png",
        "baseline/summary.json",
        "weak/muscle_forces.sto",
    ):
        assert (out / f).is_file(), f
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]  # no temporary folders left
    report = (out / "report.md").read_text()
    assert "hip_adduction_r" in report and "| weak | hip_r |" in report
    # the baseline's ground reactions, which every scenario shares (the plates carry this window: --grf auto's plates)
    assert json.loads((out / "comparison.json").read_text())["ground_reactions"]["grf"] == "auto"
    # the trial's warnings (the baseline's summary.json) on the terminal and in the report: every run shares them
    warnings = json.loads((out / "baseline" / "summary.json").read_text())["warnings"]
    assert warnings and all(f"warning: {w}" in text and f"- {w}" in report for w in warnings)
    assert (
        main(
            [
                "scenario",
                "run",
                str(tmp_path / "nope.toml"),
                "--trial",
                str(TRIAL),
                "--mass",
                "72",
                "--out",
                str(tmp_path / "o2"),
            ]
        )
        == 2
    )
    assert "nope.toml" in capsys.readouterr().err


def test_a_trial_off_the_plates_shares_the_baselines_predicted_reactions(tmp_path):
    """On the c3d.org trial (steps off the plates) the baseline is `tlem run`'s default, --grf auto, and a scenario
    shares its reactions, measured and predicted: the same joint moments (the thesis's if-then assumption), the same
    predicted frames, no warning of frames off the plates; with --grf plates both stay on the plates alone."""
    sample = Path(str(resources.files("tlem") / "data" / "examples" / "c3dorg-sample03" / "gait-pig.c3d"))
    f = scenario_file(
        tmp_path,
        """
        [[scenario]]
        name = "weak"
        [[scenario.change]]
        type = "strength"
        muscles = ["gluteus_medius"]
        factor = 0.5
        """,
    )
    motion = prepare_motion(sample, mass=64.0, settings=fast_settings(), time_range=(0.5, 1.5), ground="auto")
    run_ = run_scenarios(motion, f, fast_settings(), progress=lambda s: None)
    base, weak = run_.baseline, run_.results["weak"]
    ground = base.summary["ground_reactions"]
    assert ground["grf"] == "auto" and any(any(v) for v in ground["predicted_frames"].values())
    assert weak.summary["ground_reactions"]["predicted_frames"] == ground["predicted_frames"]
    assert "shared" in weak.summary["ground_reactions"]
    np.testing.assert_allclose(weak.moments.to_numpy(), base.moments.to_numpy(), atol=1e-9)
    assert not any("plates do not measure" in w for w in weak.summary["warnings"] + base.summary["warnings"])
    plates = run_scenarios(motion, f, fast_settings(), progress=lambda s: None, ground="plates")
    assert plates.baseline.summary["ground_reactions"]["grf"] == "plates"
    assert any("plates do not measure" in w for w in plates.results["weak"].summary["warnings"])
