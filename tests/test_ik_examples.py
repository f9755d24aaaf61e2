"""Scaling and IK on the bundled example trials (subject01, c3d.org sample 03) and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import tlem
from tlem.cli import main
from tlem.io.opensim import read_table
from tlem.io.prepare import prepare
from tlem.io.read import read_trial
from tlem.pipeline.settings import RunSettings
from tlem.stages.calibration import scale_model
from tlem.stages.inverse_kinematics import InverseKinematics

EXAMPLES = Path(tlem.__file__).parent / "data" / "examples"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "gait"


def example(rel: str) -> Path:
    for base in (EXAMPLES, SHARED):
        if (base / rel).exists():
            return base / rel
    pytest.skip(f"example data {rel} not present")


@pytest.fixture(scope="module")
def subject01():
    scaled = scale_model(
        read_trial(example("opensim-subject01/subject01_static.trc")), 72.6, 1.80, "gait2392", time_range=(1.0, 2.0)
    )
    walk = prepare(
        read_trial(example("opensim-subject01/subject01_walk1.trc")),
        cutoff={"markers": RunSettings.marker_cutoff_hz, "forces": None},
    )
    names = [n for n in scaled.placement.names if n in walk.markers.names]
    margin = np.radians(RunSettings.ik_limit_margin_deg)  # as tlem ik and tlem run
    result = InverseKinematics(scaled.model, scaled.placement.subset(names), limit_margin=margin).solve(
        np.stack([walk.markers[n] for n in names], axis=1), walk.markers.time
    )
    return scaled, result


def test_subject01_scaling(subject01):
    scaled, _ = subject01
    r = scaled.report
    assert r["static_residual_all_rms_mm"] < 10.0
    assert "R.Bicep" in r["markers_unknown"]
    f = r["factors"]
    assert 1.0 < f["femur"][1] < 1.4 and 1.0 < f["tibia"][1] < 1.4  # a 1.80 m subject vs the specimen


def test_subject01_walking_ik(subject01):
    _, result = subject01
    assert np.all(result.rms < 0.02)  # every frame below 2 cm
    ref = read_table(example("opensim-subject01/reference/subject01_walk1_ik.mot"))
    t = ref.column("time")
    ok = (result.time >= t[0]) & (result.time <= t[-1])
    for side in ("r", "l"):
        mine = result.coordinates[ok, result.coordinate_names.index(f"knee_angle_{side}")]
        theirs = -np.radians(np.interp(result.time[ok], t, ref.column(f"knee_angle_{side}")))  # gait2392: flexion < 0
        assert np.corrcoef(mine, theirs)[0, 1] > 0.99
        mine = result.coordinates[ok, result.coordinate_names.index(f"hip_flexion_{side}")]
        theirs = np.radians(np.interp(result.time[ok], t, ref.column(f"hip_flexion_{side}")))
        assert np.corrcoef(mine, theirs)[0, 1] > 0.95
        # feet flat in the static pose: the ankle's neutral agrees with OpenSim's within 3 deg (with the
        # plain marker fit of the shod feet it was +7.7 deg, the static ankle at its dorsiflexion limit)
        mine = result.coordinates[ok, result.coordinate_names.index(f"ankle_angle_{side}")]
        theirs = np.radians(np.interp(result.time[ok], t, ref.column(f"ankle_angle_{side}")))
        assert abs(np.degrees(np.mean(mine - theirs))) < 3.0


def test_subject01_hip_flexion_offset_of_the_marker_matching(subject01):
    """docs/validation/hip_muscle_actions.md matches tlem's postures to gait2392's by this walk's IK in both models:
    tlem's right hip flexion minus OpenSim's reference (gait2354) is hma.SUBJECT01_IK_HIP_FLEXION_OFFSET_DEG
    ["gait2392"] on average over 0.5-2.5 s. Fails if tlem's IK moves that offset by more than 1 deg (the page's
    matching, and the capacities it compares, would move with it); the left side within 1.5 deg of it."""
    from tlem.analyses import hip_muscle_actions as hma

    _, result = subject01
    ref = read_table(example("opensim-subject01/reference/subject01_walk1_ik.mot"))
    names = [f"hip_flexion_{s}" for s in ("r", "l")]
    mine = {n: np.degrees(result.coordinates[:, result.coordinate_names.index(n)]) for n in names}
    off = hma.posture_offsets(
        result.time, mine, ref.column("time"), {n: ref.column(n) for n in names}, names, (0.5, 2.5)
    )
    expected = hma.SUBJECT01_IK_HIP_FLEXION_OFFSET_DEG["gait2392"]
    assert len(off["hip_flexion_r"][0]) >= 100
    assert np.mean(off["hip_flexion_r"][1]) == pytest.approx(expected, abs=1.0)
    assert np.mean(off["hip_flexion_l"][1]) == pytest.approx(expected, abs=1.5)
    assert np.std(off["hip_flexion_r"][1]) < 2.5  # nearly a constant: a difference of frames, not of motions


def test_cli_scale_and_ik_on_gait_raw(tmp_path, capsys):
    c3d = example("c3dorg-sample03/gait-raw.c3d")
    assert main(["scale", str(c3d), "--mass", "75", "--out", str(tmp_path / "model")]) == 0
    out = capsys.readouterr().out
    assert "helen-hayes" in out and "first 10 frames" in out
    report = (tmp_path / "model" / "report.md").read_text()
    assert "not a static trial" in report and "LSHO" in report
    # the static frames are filtered as `tlem run` filters them (RunSettings), and the report says so
    scale_report = json.loads((tmp_path / "model" / "report.json").read_text())
    assert scale_report["static_prepare"]["cutoff_Hz"]["markers"] == RunSettings.marker_cutoff_hz
    assert f"markers {RunSettings.marker_cutoff_hz:g} Hz" in report
    assert main(["ik", str(c3d), "--model", str(tmp_path / "model"), "--out", str(tmp_path / "ik")]) == 0
    mot = read_table(tmp_path / "ik" / "coordinates.mot")
    assert mot.header["inDegrees"] == "yes" and "knee_angle_r" in mot.names and mot.data.shape[0] == 142
    # swing-phase knee flexion, degrees, while the ASIS markers are present (they drop out after frame
    # 113, the right knee marker after 129: the fit of the last frames rests on fewer markers)
    knee = mot.column("knee_angle_r")[:110]
    assert 50.0 < knee.max() < 75.0
    res = read_table(tmp_path / "ik" / "residuals.sto")
    png = tmp_path / "ik" / "ik.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000  # a drawn figure
    assert np.nanmedian(res.column("rms")) < 0.015
    # bad input: a clear error, exit status 2
    assert main(["ik", str(c3d), "--model", str(tmp_path / "nothing"), "--out", str(tmp_path / "x")]) == 2
    assert "no such model folder" in capsys.readouterr().err
    assert (
        main(
            [
                "ik",
                str(c3d),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "x"),
                "--lock",
                "knee_angle_r=200",
            ]
        )
        == 2
    )
    assert "outside its range" in capsys.readouterr().err
    # a window reaching past the trial: fitted where it has frames, and said (terminal and report.json)
    assert (
        main(["ik", str(c3d), "--model", str(tmp_path / "model"), "--out", str(tmp_path / "late"), "--time", "2.5:9"])
        == 0
    )
    assert "reaches past the trial's frames" in capsys.readouterr().out
    assert any("reaches past" in w for w in json.loads((tmp_path / "late" / "report.json").read_text())["warnings"])


def test_subject01_ankle_and_knee_against_opensim_with_the_same_weights(subject01):
    """OpenSim 4.6's IK of the same trial with uniform marker weights and its subtalar locked
    (docs/validation/opensim46, written by scripts/opensim_ik_crosscheck.py): tlem's default IK
    follows its knee and ankle angles (r > 0.99 and > 0.95, RMS about the mean offset < 3 deg)."""
    run = Path(__file__).resolve().parents[1] / "docs" / "validation" / "opensim46" / "subject01_walk1_ik_uniform.mot"
    if not run.exists():
        pytest.skip("OpenSim cross-check run not present")
    _, result = subject01
    os_run = read_table(run)
    t = os_run.column("time")
    ok = (result.time >= t[0]) & (result.time <= t[-1])
    for name, sign, r_min in (("knee_angle", -1.0, 0.99), ("ankle_angle", 1.0, 0.95)):
        for side in ("r", "l"):
            mine = np.degrees(result.coordinates[ok, result.coordinate_names.index(f"{name}_{side}")])
            theirs = sign * np.interp(result.time[ok], t, os_run.column(f"{name}_{side}"))
            d = mine - theirs
            assert np.corrcoef(mine, theirs)[0, 1] > r_min, (name, side)
            assert np.sqrt(np.mean((d - d.mean()) ** 2)) < 3.0, (name, side)


def test_subject01_tibia_and_foot_follow_the_reference_segments(subject01):
    """The sagittal rotations of gait2392's tibiae and feet along the reference IK (computed by
    OpenSim, docs/validation/opensim46/segment_pitch.csv): tlem's default IK follows each segment
    (r > 0.995, RMS about the mean < 2.5 deg; measured 0.997-0.999 and 1.0-1.9 deg), and its foot
    rotation on the tibia, the quantity the reference's ankle angle is, comes closer to the
    reference than OpenSim's own IK with the same uniform marker weights."""
    from tlem.stages.inverse_kinematics import rotation_from_first_deg, segment_rotations

    pitch = Path(__file__).resolve().parents[1] / "docs" / "validation" / "opensim46" / "segment_pitch.csv"
    if not pitch.exists():
        pytest.skip("OpenSim cross-check run not present")
    scaled, result = subject01
    cols = np.genfromtxt(pitch, delimiter=",", names=True, deletechars="")
    t = cols["time"]
    sel = (result.time >= t[0] - 1e-9) & (result.time <= t[-1] + 1e-9)
    assert np.allclose(result.time[sel], t, atol=1e-6)
    rot = segment_rotations(scaled.model, result.q[sel], ("tibia_r", "foot_r", "tibia_l", "foot_l"))
    for side in ("r", "l"):
        mine = {b: rotation_from_first_deg(rot[f"{b}_{side}"])[:, 2] for b in ("tibia", "foot")}
        ref = {"tibia": cols[f"reference:tibia_{side}"], "foot": cols[f"reference:calcn_{side}"]}
        for b in ("tibia", "foot"):
            d = mine[b] - ref[b]
            assert np.corrcoef(mine[b], ref[b])[0, 1] > 0.995, (b, side)
            assert np.std(d) < 2.5, (b, side)
        ankle_ref = ref["foot"] - ref["tibia"]
        r_tlem = np.corrcoef(mine["foot"] - mine["tibia"], ankle_ref)[0, 1]
        r_opensim = np.corrcoef(cols[f"uniform:calcn_{side}"] - cols[f"uniform:tibia_{side}"], ankle_ref)[0, 1]
        assert r_tlem > r_opensim, side


def test_cli_ik_marker_weights(tmp_path, capsys):
    """``tlem ik --weight MARKER=W``: a heavier marker is fitted more closely (in least squares a
    marker's residual cannot grow with its own weight), weight 0 leaves it out, and the weights
    used are in the report; bad names and values are clear errors (exit 2)."""
    c3d = example("c3dorg-sample03/gait-raw.c3d")
    assert main(["scale", str(c3d), "--mass", "75", "--out", str(tmp_path / "model")]) == 0
    window = ["--time", "0.3:0.9"]
    assert main(["ik", str(c3d), "--model", str(tmp_path / "model"), "--out", str(tmp_path / "plain"), *window]) == 0
    assert (
        main(
            [
                "ik",
                str(c3d),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "weighted"),
                *window,
                "--weight",
                "RANK=20",
                "--weight",
                "LTOE=0",
            ]
        )
        == 0
    )
    capsys.readouterr()
    import json

    plain = json.loads((tmp_path / "plain" / "report.json").read_text())
    weighted = json.loads((tmp_path / "weighted" / "report.json").read_text())
    assert plain["per_marker"]["RANK"]["weight"] == 1.0 and weighted["per_marker"]["RANK"]["weight"] == 20.0
    assert weighted["per_marker"]["RANK"]["rms_mm"] < 0.5 * plain["per_marker"]["RANK"]["rms_mm"]
    assert "LTOE" not in weighted["per_marker"] and weighted["markers_not_used"]["weight_zero"] == ["LTOE"]
    assert "| RANK | 20 |" in (tmp_path / "weighted" / "report.md").read_text()
    for bad, message in (
        (["--weight", "NOPE=2"], "NOPE, which is not among the fitted markers"),
        (["--weight", "RANK=-1"], "--weight expects MARKER=W"),
        (["--weight", "RANK"], "--weight expects MARKER=W"),
    ):
        assert main(["ik", str(c3d), "--model", str(tmp_path / "model"), "--out", str(tmp_path / "x"), *bad]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def _walk_copy(tmp_path, blank_frames: int) -> Path:
    """The bundled subject01 walk in tmp_path with its first ``blank_frames`` frames without markers
    (every marker field empty, as in files whose first frame has no markers), and its ground reactions beside it."""
    import shutil

    src = example("opensim-subject01/subject01_walk1.trc")
    for name in ("subject01_walk1_grf.mot", "subject01_walk1_grf.xml"):
        shutil.copy(src.parent / name, tmp_path / name)
    lines = src.read_text().split("\n")
    first = next(i for i, line in enumerate(lines) if line.split("\t")[0].strip() == "1")
    for i in range(first, first + blank_frames):
        cols = lines[i].split("\t")
        lines[i] = "\t".join(cols[:2] + [""] * (len(cols) - 2))
    out = tmp_path / "subject01_walk1.trc"
    out.write_text("\n".join(lines))
    return out


def test_first_frames_without_markers_are_skipped_and_named(tmp_path, monkeypatch):
    """A walk whose first frames have no markers runs, the warning names the times left out, and
    ``time_range`` makes IK solve only the frames of that range that have markers."""
    from tlem.pipeline.gait import prepare_motion
    from tlem.stages import inverse_kinematics

    walk = _walk_copy(tmp_path, 3)
    solved = []
    original = inverse_kinematics.InverseKinematics.solve

    def spy(self, measured, *args, **kwargs):
        solved.append(len(measured))
        return original(self, measured, *args, **kwargs)

    monkeypatch.setattr(inverse_kinematics.InverseKinematics, "solve", spy)
    t = read_trial(walk).markers.time
    motion = prepare_motion(
        walk,
        static=example("opensim-subject01/subject01_static.trc"),
        mass=72.6,
        height=1.80,
        time_range=(t[0], t[0] + 0.3),
    )
    skipped = [w for w in motion.warnings if "skipped" in w]
    assert len(skipped) == 1 and f"{t[0]:.3f}–{t[2]:.3f} s (3 frames)" in skipped[0]
    assert motion.time[0] == pytest.approx(t[3])
    window = int(np.sum((t >= t[0]) & (t <= t[0] + 0.3)))
    margin = 2.0 / RunSettings().coordinate_cutoff_hz  # fitted beyond the range for the filters (prepare_motion)
    fitted = int(np.sum(t <= t[0] + 0.3 + margin)) - 3
    assert solved[-1] == fitted == motion.timing["inverse_kinematics"]["frames"]  # (earlier solves: the static's)
    assert motion.time.size == window - 3
    assert np.isfinite(motion.dynamics.tau).all()


def test_time_range_cuts_the_inverse_kinematics(monkeypatch):
    """``--time`` is applied before IK: IK solves the frames of the window only (it solved every
    frame of the walk and cut afterwards), and the timing reports those frames."""
    from tlem.pipeline.gait import prepare_motion
    from tlem.stages import inverse_kinematics

    solved = []
    original = inverse_kinematics.InverseKinematics.solve

    def spy(self, measured, *args, **kwargs):
        solved.append(len(measured))
        return original(self, measured, *args, **kwargs)

    monkeypatch.setattr(inverse_kinematics.InverseKinematics, "solve", spy)
    walk = example("opensim-subject01/subject01_walk1.trc")
    t = read_trial(walk).markers.time
    motion = prepare_motion(
        walk, static=example("opensim-subject01/subject01_static.trc"), mass=72.6, height=1.80, time_range=(0.6, 0.8)
    )
    inside = int(np.sum((t >= 0.6) & (t <= 0.8)))
    margin = 2.0 / RunSettings().coordinate_cutoff_hz  # fitted beyond the range for the filters (prepare_motion)
    fitted = int(np.sum((t >= 0.6 - margin) & (t <= 0.8 + margin)))
    assert solved[-1] == fitted == motion.timing["inverse_kinematics"]["frames"] < t.size
    assert motion.time.size == inside


def test_cli_ik_skips_frames_without_markers(tmp_path, capsys):
    """``tlem ik`` on a walk whose first frames have no markers: the other frames are fitted, and
    the frames left out are named by time on the terminal and in report.json."""
    walk = _walk_copy(tmp_path, 2)
    static = example("opensim-subject01/subject01_static.trc")
    assert (
        main(
            [
                "scale",
                str(static),
                "--mass",
                "72.6",
                "--height",
                "1.8",
                "--time",
                "1.0:1.2",
                "--out",
                str(tmp_path / "model"),
            ]
        )
        == 0
    )
    capsys.readouterr()
    scale_report = json.loads((tmp_path / "model" / "report.json").read_text())
    assert scale_report["static_frames"] == "frames from 1 s to 1.2 s"  # --time START:STOP, as `tlem run --time`
    t = read_trial(walk).markers.time
    assert (
        main(
            [
                "ik",
                str(walk),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "ik"),
                "--time",
                f":{(t[20] + t[21]) / 2:.6f}",
            ]
        )
        == 0
    )
    expected = f"skipped: {t[0]:.3f}–{t[1]:.3f} s (2 frames)"
    assert expected in " ".join(capsys.readouterr().out.split())
    report = json.loads((tmp_path / "ik" / "report.json").read_text())
    assert report["frames"] == 19 and expected in report["warnings"][0]


def test_cli_ik_with_an_opensim_ik_setup(tmp_path, capsys):
    """`tlem ik --ik-setup`: the set-up's weights, its subtalar task (held near 0) and its time range are
    used, a --weight on top overrides the file, unknown and ignored items are named; a file that is not an
    IK set-up is one clear error (exit 2) and no output."""
    static = example("opensim-subject01/subject01_static.trc")
    walk = example("opensim-subject01/subject01_walk1.trc")
    assert (
        main(
            [
                "scale",
                str(static),
                "--mass",
                "72.6",
                "--height",
                "1.8",
                "--time",
                "1.0:1.2",
                "--out",
                str(tmp_path / "model"),
            ]
        )
        == 0
    )
    markers = [
        "R.ASIS",
        "L.ASIS",
        "V.Sacral",
        "R.Thigh.Upper",
        "R.Thigh.Front",
        "R.Thigh.Rear",
        "R.Shank.Upper",
        "R.Shank.Front",
        "R.Shank.Rear",
        "R.Heel",
        "R.Midfoot.Sup",
        "R.Midfoot.Lat",
        "R.Toe.Tip",
        "No.Such.Marker",
    ]
    tasks = "".join(
        f'<IKMarkerTask name="{m}"><apply>true</apply><weight>{10 if m in ("R.Heel", "R.ASIS") else 1}'
        "</weight></IKMarkerTask>"
        for m in markers
    )
    tasks += (
        '<IKCoordinateTask name="subtalar_angle_r"><apply>true</apply><weight>1000</weight>'
        "<value_type>default_value</value_type><value>0</value></IKCoordinateTask>"
        '<IKCoordinateTask name="mtp_angle_r"><apply>true</apply><weight>1000</weight>'
        "<value_type>default_value</value_type><value>0</value></IKCoordinateTask>"
    )
    setup = tmp_path / "setup.xml"
    setup.write_text(
        f'<OpenSimDocument><InverseKinematicsTool name="t"><constraint_weight>20</constraint_weight>'
        f"<IKTaskSet><objects>{tasks}</objects></IKTaskSet><time_range>0.5 1.0</time_range>"
        "</InverseKinematicsTool></OpenSimDocument>"
    )
    assert (
        main(
            [
                "ik",
                str(walk),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "ik"),
                "--ik-setup",
                str(setup),
                "--weight",
                "R.ASIS=4",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "No.Such.Marker" in out and "mtp_angle_r" in out and "constraint_weight" in out
    report = json.loads((tmp_path / "ik" / "report.json").read_text())
    assert report["per_marker"]["R.Heel"]["weight"] == 10 and report["per_marker"]["R.ASIS"]["weight"] == 4
    assert "L.Heel" not in report["per_marker"]  # no task in the set-up: not fitted, as in OpenSim
    assert report["ik_setup"]["unknown_markers"] == ["No.Such.Marker"]
    mot = read_table(tmp_path / "ik" / "coordinates.mot")
    assert mot.column("time")[0] >= 0.5 - 1e-9 and mot.column("time")[-1] <= 1.0 + 1e-9
    assert np.max(np.abs(mot.column("subtalar_angle_r"))) < 0.5  # deg: held by the weight-1000 task
    free = tmp_path / "free.xml"  # the same without the subtalar task: the subtalar moves
    free.write_text(setup.read_text().replace("subtalar_angle_r", "subtalar_angle_x"))
    assert (
        main(
            [
                "ik",
                str(walk),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "free"),
                "--ik-setup",
                str(free),
            ]
        )
        == 0
    )
    assert "subtalar_angle_x (not a tlem coordinate)" in capsys.readouterr().out
    assert np.max(np.abs(read_table(tmp_path / "free" / "coordinates.mot").column("subtalar_angle_r"))) > 2.0
    scale = tmp_path / "scale.xml"
    scale.write_text('<OpenSimDocument><ScaleTool name="x"/></OpenSimDocument>')
    assert (
        main(
            [
                "ik",
                str(walk),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "x"),
                "--ik-setup",
                str(scale),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "scale.xml" in err and "not an OpenSim IK set-up" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_an_ik_run_from_python_is_the_command_s(subject01, tmp_path, capsys):
    """``tlem.pipeline.ik.run_ik`` on the scaled model in memory fits what ``tlem ik`` writes from the model's folder
    (the same angles: the command is this call and the writing), every frame below 2 cm RMS."""
    from tlem.output.calibration import save_scaled
    from tlem.pipeline.ik import run_ik

    scaled, _ = subject01
    walk = example("opensim-subject01/subject01_walk1.trc")
    run = run_ik(walk, scaled.model, time_range=(0.6, 0.9), locked_deg={"subtalar_angle_r": 0.0})
    assert run.frames == len(run.result.time) > 10 and np.all(run.result.rms < 0.02)
    assert run.report["model"] == "" and run.report["warnings"] == []
    save_scaled(scaled, tmp_path / "model")
    assert (
        main(
            [
                "ik",
                str(walk),
                "--model",
                str(tmp_path / "model"),
                "--out",
                str(tmp_path / "ik"),
                "--time",
                "0.6:0.9",
                "--lock",
                "subtalar_angle_r=0",
            ]
        )
        == 0
    )
    capsys.readouterr()
    written = read_table(tmp_path / "ik" / "coordinates.mot")
    np.testing.assert_allclose(written.column("time"), run.result.time, atol=1e-9)
    k = run.result.coordinate_names.index("knee_angle_r")
    np.testing.assert_allclose(np.radians(written.column("knee_angle_r")), run.result.coordinates[:, k], atol=1e-6)


def test_run_ik_takes_a_trial_and_no_time_range(subject01):
    """``run_ik`` takes a Trial as ``run_gait`` does (it refused one: "a trial is read from a file path"), and
    ``time_range=None`` (run_gait's "the whole trial"; a TypeError before): the same fit as from the file."""
    import dataclasses

    from tlem.pipeline.ik import run_ik

    scaled, _ = subject01
    walk = read_trial(example("opensim-subject01/subject01_walk1.trc"))
    keep = (walk.markers.time >= 0.6) & (walk.markers.time <= 0.9)
    part = dataclasses.replace(
        walk,
        sources=(),  # built in Python: no file
        markers=dataclasses.replace(walk.markers, time=walk.markers.time[keep], positions=walk.markers.positions[keep]),
    )
    from_trial = run_ik(part, scaled.model, time_range=None)
    from_file = run_ik(example("opensim-subject01/subject01_walk1.trc"), scaled.model, time_range=(0.6, 0.9))
    assert from_trial.frames == keep.sum() == from_file.frames
    np.testing.assert_allclose(from_trial.result.coordinates, from_file.result.coordinates, atol=np.radians(2.0))


def test_a_fit_with_fewer_equations_than_coordinates_is_warned_of(subject01):
    """Helen Hayes labels on OpenSim's subject01 walk match 5 markers: 15 coordinates for the model's 21 free ones.
    The fit's sub-millimetre residual then says nothing of the angles; the run says so (it said nothing). The
    trial's own markers give no such warning."""
    from tlem.pipeline.ik import run_ik

    scaled, _ = subject01
    walk = example("opensim-subject01/subject01_walk1.trc")
    few = run_ik(walk, scaled.model, markerset="helen-hayes", time_range=(0.5, 0.6))
    assert any(
        "the fit is underdetermined: 5 markers (15 coordinates) for 21 free" in w for w in few.report["warnings"]
    )
    own = run_ik(walk, scaled.model, time_range=(0.5, 0.6))
    assert not any("underdetermined" in w for w in own.report["warnings"])


def test_the_reports_limit_margin_is_the_degrees_given(subject01):
    """report.json's ``limit_margin_deg`` is 15 as given (the round trip through radians wrote 14.999999999999998)."""
    from tlem.pipeline.ik import run_ik

    scaled, _ = subject01
    run = run_ik(example("opensim-subject01/subject01_walk1.trc"), scaled.model, time_range=(0.5, 0.55))
    assert run.result.settings["limit_margin_deg"] == RunSettings.ik_limit_margin_deg == 15.0
