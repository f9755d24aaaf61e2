"""Mistakes a new user makes, each one line naming the file or the value and what is wrong, status 2, nothing
written (found by trying the commands as a new user would)."""

from __future__ import annotations

import json

import pytest

from tlem.cli import main


def one_error(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return err


def test_view_of_a_missing_folder_says_so(tmp_path, capsys):
    err = one_error(capsys, ["view", str(tmp_path / "nothing"), "--html", str(tmp_path / "v.html")])
    assert "no such file or folder" in err and not (tmp_path / "v.html").exists()


def test_view_of_a_scaled_model_folder_points_at_model(tmp_path, capsys):
    (tmp_path / "model.json").write_text(json.dumps({"format": "tlem scaled model"}))
    err = one_error(capsys, ["view", str(tmp_path), "--html", str(tmp_path / "v.html")])
    assert f"--model {tmp_path}" in err


def test_batch_of_a_folder_is_not_a_missing_file(tmp_path, capsys):
    err = one_error(capsys, ["batch", str(tmp_path), "--out", str(tmp_path / "out")])
    assert "a folder, not a session file" in err and not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (
            ["moment-arms", "--muscle", "gluteus_medius_r", "--coordinate", "hip_flexion_r", "--range", "0:200"],
            ["--range", "hip_flexion_r = 200", "-12.1 to 121.3"],
        ),
        (
            [
                "moment-arms",
                "--muscle",
                "gluteus_medius_r",
                "--coordinate",
                "hip_flexion_r",
                "--range",
                "0:90:30",
                "--at",
                "knee_angle_r=400",
            ],
            ["--at", "knee_angle_r = 400"],
        ),
        (["render", "--at", "knee_angle_r=400"], ["--at", "knee_angle_r = 400", "0.0 to 141.2"]),
    ],
)
def test_angles_far_outside_a_joints_range_are_refused(tmp_path, capsys, argv, words):
    out = tmp_path / ("x.png" if argv[0] == "render" else "x.csv")
    err = one_error(capsys, [*argv, "--out", str(out)])
    for w in words:
        assert w in err, err
    assert not out.exists()


def test_a_scenario_naming_no_muscle_stops_before_the_motion_is_prepared(tmp_path, capsys):
    from pathlib import Path

    import tlem

    example = Path(tlem.__file__).parent / "data" / "examples" / "opensim-subject01"
    scenario = tmp_path / "bad.toml"
    scenario.write_text(
        'title = "bad"\n[[scenario]]\nname = "x"\nlabel = "x"\n[[scenario.change]]\n'
        'type = "strength"\nmuscles = ["gluteus_medus_r"]\nfactor = 0.5\n'
    )
    assert (
        main(
            [
                "scenario",
                "run",
                str(scenario),
                "--trial",
                str(example / "subject01_walk1.trc"),
                "--mass",
                "72.6",
                "--out",
                str(tmp_path / "out"),
            ]
        )
        == 2
    )
    captured = capsys.readouterr()
    assert "preparing the motion" not in captured.out and "did you mean gluteus_medius_r" in captured.err
    assert not (tmp_path / "out").exists()


# --- issue 28's corpus: absurd requests that ran to exit 0 or a traceback ------------------------------------------


def _subject01():
    from pathlib import Path

    import tlem

    return Path(tlem.__file__).parent / "data" / "examples" / "opensim-subject01"


def test_a_scenario_with_every_muscle_at_factor_0_is_one_line(tmp_path, capsys):
    """Was a traceback from the muscle layer ("a MuscleModel needs at least one element") after the scenario check."""
    import tlem

    groups = sorted(set(tlem.load_model().muscles.mmodel.tags["group"]))  # every element of both legs
    scenario = tmp_path / "none.toml"
    scenario.write_text(
        'title = "none"\n[[scenario]]\nname = "paralysed"\nlabel = "x"\n[[scenario.change]]\n'
        f'type = "strength"\nmuscles = {json.dumps(groups)}\nfactor = 0\n'
    )
    err = one_error(
        capsys,
        [
            "scenario",
            "run",
            str(scenario),
            "--trial",
            str(_subject01() / "subject01_walk1.trc"),
            "--mass",
            "72.6",
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert str(scenario) in err and "paralysed" in err and "every muscle element has F_max factor 0" in err, err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("iterations", ["0", "-3"])
def test_ik_with_no_iterations_is_refused(tmp_path, capsys, iterations):
    """`tlem ik --max-iterations 0` (or -3) wrote the unfitted first guess (245 mm RMS) and exited 0."""
    model = tmp_path / "model"
    model.mkdir()
    err = one_error(
        capsys,
        [
            "ik",
            str(_subject01() / "subject01_walk1.trc"),
            "--model",
            str(model),
            "--max-iterations",
            iterations,
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert "--max-iterations must be at least 1" in err and f"not {iterations}" in err, err
    assert not (tmp_path / "out").exists()


def test_an_option_of_the_wrong_type_is_one_line(capsys):
    """`--mass abc` printed the 13-line usage before the error."""
    with pytest.raises(SystemExit) as stop:
        main(["run", "walk.trc", "--mass", "abc", "--out", "x"])
    assert stop.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err == "tlem run: error: argument --mass: invalid float value: 'abc' (the options: tlem run --help)", err


def test_all_zero_ground_reactions_name_the_mot(tmp_path, capsys):
    """An all-zero _grf.mot said "no ground reactions on the feet", naming the .trc."""
    import shutil

    example = _subject01()
    for name in ("subject01_walk1.trc", "subject01_walk1_grf.xml"):
        shutil.copy(example / name, tmp_path / name)
    lines = (example / "subject01_walk1_grf.mot").read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 2
    zero = [line.split("\t")[0] + "\t0" * (len(line.split("\t")) - 1) for line in lines[k:]]
    mot = tmp_path / "subject01_walk1_grf.mot"
    mot.write_text("\n".join(lines[:k] + zero) + "\n")
    err = one_error(
        capsys,
        [
            "run",
            str(tmp_path / "subject01_walk1.trc"),
            "--static",
            str(example / "subject01_static.trc"),
            "--mass",
            "72.6",
            "--time",
            "0.6:0.9",
            "--out",
            str(tmp_path / "out"),
        ],
    )
    assert err.startswith(f"tlem run: error: {mot}: the ground reactions are 0 N at most in every sample"), err
    assert "no foot loads a plate" in err and not (tmp_path / "out").exists()


def test_options_that_say_nothing_alone_or_twice_are_refused(tmp_path, capsys):
    """`--coordinates-model` without `--coordinates` was accepted and ignored; a channel given twice to `--emg` kept
    the last muscle unseen. Both are one line, before anything runs."""
    trc = str(_subject01() / "subject01_walk1.trc")
    out = str(tmp_path / "out")
    err = one_error(capsys, ["run", trc, "--mass", "72.6", "--coordinates-model", "gait2392", "--out", out])
    assert "--coordinates-model" in err and "--coordinates file" in err
    err = one_error(capsys, ["run", trc, "--mass", "72.6", "--emg", "EMG1=soleus_r", "--emg", "EMG1=tibialis_anterior_r",
                             "--out", out])  # fmt: skip
    assert "EMG1 is mapped twice" in err and "soleus_r" in err and "tibialis_anterior_r" in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", ["run", "inspect"])
def test_grf_file_with_a_c3d_trial_is_refused_before_the_run(tmp_path, capsys, command):
    """--grf FILE with a .c3d trial was left unread (the plates' results, the file recorded as an input)."""
    from pathlib import Path

    import tlem

    c3d = Path(tlem.__file__).parent / "data" / "examples" / "c3dorg-sample03" / "gait-pig.c3d"
    mot = _subject01() / "subject01_walk1_grf.mot"
    argv = [command, str(c3d), "--grf", str(mot)]
    if command == "run":
        argv += ["--mass", "64", "--time", "0.5:1.5", "--plots", "none", "--out", str(tmp_path / "g")]
    err = one_error(capsys, argv)
    assert f"{c3d}: --grf {mot}: a .c3d trial carries its own force plates" in err, err
    assert "goes with a .trc trial only" in err and not (tmp_path / "g").exists()


def test_stances_given_to_no_foot_say_why_in_the_error(tmp_path, capsys):
    """An error stops the run before its warnings are printed: the plates' stances given to no foot say why in the
    error itself (it had said "the warnings say why", and none were shown). The c3d.org trial with every third byte
    of its data block set to 0xff."""
    from pathlib import Path

    import tlem

    data = bytearray(
        (Path(tlem.__file__).parent / "data" / "examples" / "c3dorg-sample03" / "gait-pig.c3d").read_bytes()
    )
    data[19000::3] = b"\xff" * len(data[19000::3])
    c3d = tmp_path / "garbage.c3d"
    c3d.write_bytes(bytes(data))
    err = one_error(capsys, ["run", str(c3d), "--mass", "64", "--plots", "none", "--out", str(tmp_path / "o")])
    assert "given to no foot (why: " in err and "neither foot's markers are over the plate" in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "option, value, words",
    [
        ("--specimen-mass", "-1", "argument --specimen-mass: must be a positive finite number of kg, got '-1'"),
        ("--first-frames", "0", "--first-frames must be at least 1"),
    ],
)
def test_scale_options_out_of_range_name_the_option(tmp_path, capsys, option, value, words):
    """`tlem scale --specimen-mass -1` said "mass ratio -72.6 must be positive" (no option named); `--first-frames 0`
    or -3 was accepted. Both name the option now, before anything is read."""
    static = str(_subject01() / "subject01_static.trc")
    argv = ["scale", static, "--mass", "72.6", option, value, "--out", str(tmp_path / "m")]
    try:
        code = main(argv)
    except SystemExit as stop:  # argparse's own
        code = stop.code
    assert code == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1, err
    assert not (tmp_path / "m").exists()
