"""Commands run to completion (in process, short windows), with their output's content checked against what
the model, the stored reference run or finite differences fix: ``tlem info``, ``render``, ``demo``,
``check-paths`` (the sweep, without ``--bones``) and ``moment-arms``' values."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import reference_runs as rr

from tlem.cli import main


def test_info_lists_the_muscle_names_a_scenario_takes(capsys, tlem_model):
    """`tlem info --muscles --json`: every group and part with its elements per side, each name selectable with a
    side (what scenario files and --emg take), the parts' elements adding up to one side's."""
    assert main(["info", "--muscles", "--json"]) == 0
    names = json.loads(capsys.readouterr().out)
    mu = tlem_model.muscles
    assert sum(n for parts in names.values() for n in parts.values()) == len(mu.names) // 2
    for group, parts in names.items():
        assert len(mu.select(f"{group}_l")) == sum(parts.values())
        for part, n in parts.items():
            assert len(mu.select(f"{part}_r")) == n


def test_info_reports_the_models_masses_coordinates_and_elements(capsys, tlem_model):
    assert main(["info", "--json", "--mass", "72.6", "--height", "1.80"]) == 0
    info = json.loads(capsys.readouterr().out)
    pm = tlem_model.pin_model  # the same mass and stature
    assert info["dof"] == pm.nv == 21 and info["nq"] == pm.nq
    assert info["body_mass_kg"] == 72.6
    # the segments' masses are the body's (Dumas et al. fractions scaled to 72.6 kg) and Pinocchio's inertias'
    masses = {s["name"]: s["mass_kg"] for s in info["segments"]}
    assert sum(masses.values()) == pytest.approx(72.6, abs=1e-3)
    assert sum(pm.inertias[j].mass for j in range(1, pm.njoints)) == pytest.approx(72.6, abs=1e-6)
    for name, mass in masses.items():
        if name.startswith("patella"):  # a massless driven frame on the tibia
            assert mass == 0.0
            continue
        assert mass == pytest.approx(pm.inertias[pm.frames[pm.getFrameId(name)].parentJoint].mass, abs=1e-3), name
    assert masses["femur_r"] == masses["femur_l"] and masses["tibia_r"] == masses["tibia_l"]
    assert info["muscle_elements"] == len(tlem_model.muscles.names) == 2 * info["muscle_elements_per_side"]["r"]
    names = [c["name"] for c in info["coordinates"]]
    assert names == list(tlem_model.coordinate_names)
    assert main(["info"]) == 0  # the table
    out = capsys.readouterr().out
    assert "femur_r" in out and "knee_angle_r" in out


def test_render_draws_the_posture_it_is_given(tmp_path, capsys):
    from matplotlib.image import imread

    assert main(["render", "--out", str(tmp_path / "neutral.png")]) == 0
    assert main(["render", "--out", str(tmp_path / "knee.png"), "--at", "knee_angle_r=60"]) == 0
    neutral, knee = imread(tmp_path / "neutral.png"), imread(tmp_path / "knee.png")
    assert neutral.shape == knee.shape and neutral.shape[1] > neutral.shape[0]  # front and side views side by side
    background = neutral[0, 0]
    drawn = np.abs(neutral[..., :3] - background[:3]).sum(axis=-1) > 0.05
    assert 0.02 < drawn.mean() < 0.6  # bones drawn, not an empty or a filled canvas
    changed = np.abs(knee[..., :3] - neutral[..., :3]).sum(axis=-1) > 0.05
    assert changed.mean() > 0.002  # the flexed right knee moves the shank and foot in the picture


def test_demo_runs_the_bundled_walk_and_gives_the_reference_forces(tmp_path, capsys):
    """``tlem demo --time`` over the reference window's first 0.3 s: its contact_forces.sto is the stored
    reference run's (IFDO is causal: the window's frames have the reference's activation history)."""
    from tlem.io.opensim import read_table

    a = rr.RUNS["subject01"]["time_range"][0]
    out = tmp_path / "demo"
    assert main(["demo", "--time", f"{a}:{a + 0.3}", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"] == rr.load("subject01")[2]["settings"]
    table = read_table(out / "contact_forces.sto")
    time, ref, _ = rr.load("subject01")
    n = len(table.data)
    assert n >= 15  # 0.3 s at 60 Hz
    np.testing.assert_allclose(table.data[:, 0], time[:n], atol=1e-6)
    weight = 72.6 * 9.81
    for joint in rr.JOINTS:
        mine = np.column_stack([table.column(f"{joint}_{x}_N") for x in "xyz"])
        assert np.abs(mine - ref[joint][:n, :3]).max() / weight * 100 < 0.5, joint
    assert "subject01 walk" in capsys.readouterr().out
    for name in ("coordinates.mot", "muscle_forces.sto", "contact_forces.png", "viewer.npz"):
        assert (out / name).stat().st_size > 1000, name


def _sweep_size(model, step):
    """Sweeps and configurations of tlem.analyses.moment_arms.check_paths, counted from the coordinate ranges:
    every coordinate but the pelvis's alone, and each hip coordinate with another at -30 and +30 deg."""
    sweeps = [c.name for c in model.coordinates[6:]]
    for side in "rl":
        hip = [f"hip_{k}_{side}" for k in ("flexion", "adduction", "rotation")]
        sweeps += [s for s in hip for o in hip if o != s for _ in (-30, 30)]
    names = model.coordinate_names
    n = sum(len(np.arange(*np.rad2deg(model.coordinates[names.index(s)].range) + [0, 1e-9], step)) for s in sweeps)
    return len(sweeps), n


def test_check_paths_sweeps_every_coordinate_and_its_findings_hold(capsys):
    import tlem

    assert main(["check-paths", "--json", "--step", "2"]) in (0, 1)
    report = json.loads(capsys.readouterr().out)
    model = tlem.load_model()
    assert (report["sweeps"], report["configurations"]) == _sweep_size(model, 2.0)
    assert report["ok"] == (not report["problems"])
    mu, names = model.muscles, model.coordinate_names
    for p in report["problems"]:
        assert p["element"] in mu.names and p["coordinate"] in names
        lo, hi = np.rad2deg(model.coordinates[names.index(p["coordinate"])].range)
        assert lo - 1e-9 <= p["angle_deg"] <= hi + 1e-9
        if p["kind"] == "inside surface" and not p["coordinate"].startswith("hip"):  # swept alone
            # the reported posture, computed again: the element's path point is inside its surface
            q = model.configuration({p["coordinate"]: p["angle_deg"]}, degrees=True)
            mu.kinematics(q)
            inside = {mu.names[mu.mmodel.wrap_element[w]] for w in np.flatnonzero(mu._mdata.inside)}
            assert p["element"] in inside, p


@pytest.mark.parametrize(
    "argv, said",
    [
        (["--step", "0"], "argument --step: must be a positive finite number of degrees, got '0'"),
        (["--step", "-1"], "argument --step: must be a positive finite number of degrees, got '-1'"),
        (["--bones", "--step", "nan"], "argument --step: must be a positive finite number of degrees, got 'nan'"),
        (["--bones", "--threshold", "inf"], "argument --threshold: must be a positive finite number of mm"),
    ],
)
def test_check_paths_refuses_a_step_that_sweeps_nothing(capsys, argv, said):
    """`check-paths --step 0` gave a ValueError traceback; `--step -1` swept no configuration and said "no problems"
    with exit status 0. Now argparse's one-line error, status 2, before the model is loaded."""
    with pytest.raises(SystemExit) as stop:
        main(["check-paths", *argv])
    assert stop.value.code == 2
    captured = capsys.readouterr()
    assert said in captured.err and captured.err.count("\n") == 1 and "no problems" not in captured.out


@pytest.mark.parametrize("value", ["0:90:nan", "nan:90", "0:inf", "0:90:1e-12", "0:90:0"])
def test_moment_arms_refuses_a_range_it_cannot_sweep(tmp_path, capsys, value):
    """--range with nan or inf gave "cannot convert float NaN to integer" or OverflowError tracebacks, and a step of
    1e-12 numpy's MemoryError (655 TiB); now one line naming --range, status 2, no CSV."""
    out = tmp_path / "arms.csv"
    argv = ["moment-arms", "--muscle", "gluteus_medius_r", "--coordinate", "hip_flexion_r", f"--range={value}"]
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and "--range" in err and repr(value) in err
    assert not out.exists()


def test_moment_arms_command_gives_the_length_gradient(tmp_path, tlem_model):
    """The CSV's moment arms are -dL/dq of the generic model's element lengths (central differences here)."""
    import tlem

    out = tmp_path / "arms.csv"
    assert (
        main(
            [
                "moment-arms",
                "--muscle",
                "gluteus_medius_r",
                "--coordinate",
                "hip_flexion_r",
                "--range",
                "-10:60:35",
                "--at",
                "hip_adduction_r=10",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    lines = [ln for ln in out.read_text().splitlines() if not ln.startswith("#")]
    header = lines[0].split(",")
    values = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    np.testing.assert_allclose(values[:, 0], [-10, 25, 60])
    model = tlem.load_model()
    mu = model.muscles
    cols = [mu.names.index(n) for n in header[1:]]
    assert sorted(cols) == sorted(mu.select("gluteus_medius_r").tolist())
    h = 1e-4  # rad
    for row in values:
        lengths = [
            mu.lengths(
                model.configuration({"hip_flexion_r": np.radians(row[0]) + s, "hip_adduction_r": np.radians(10)})
            )[cols]
            for s in (h, -h)
        ]
        fd = -(lengths[0] - lengths[1]) / (2 * h)
        np.testing.assert_allclose(row[1:], fd, atol=2e-6)  # the CSV's 6 decimals (1e-6 m) and the FD error
        assert np.abs(row[1:]).max() > 0.01  # gluteus medius: centimetres, not zeros


@pytest.mark.parametrize(
    "extra, words",
    [
        (["--at", "hip_flexion_r=30"], "--at hip_flexion_r: that is the coordinate the curve sweeps"),
        (["--plot", "arms.jpg"], "the plot is written as PNG"),
    ],
)
def test_moment_arms_refuses_what_it_would_not_do(tmp_path, capsys, monkeypatch, extra, words):
    """An --at on the swept coordinate was written into the CSV's header and ignored; a --plot named .jpg received PNG
    bytes. Both are one line now, status 2, no file."""
    monkeypatch.chdir(tmp_path)
    argv = ["moment-arms", "--muscle", "gluteus_medius_r", "--coordinate", "hip_flexion_r", "--range", "0:10"]
    assert main([*argv, *extra, "--out", "arms.csv"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_strength_refuses_an_at_on_the_swept_coordinate(tmp_path, capsys):
    out = tmp_path / "s"
    argv = ["strength", "--coordinate", "knee_angle_r", "--at", "knee_angle_r=30", "--step", "30", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--at knee_angle_r: that is the coordinate the curve sweeps" in err, err
    assert not out.exists()


@pytest.mark.parametrize("option", [["--side", "l"], ["--threshold", "5"], ["--every", "2"]])
def test_check_paths_refuses_a_bones_option_without_bones(capsys, option):
    """`tlem check-paths --side l` without --bones swept the paths and ignored the side; an option of --bones given
    without it is one line now, status 2."""
    assert main(["check-paths", *option]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{option[0]}: an option of --bones" in err, err
