"""Plausibility checks of the gait run (issue 16): absurd inputs refused or warned, never printed as results.

Each case is a copy of the bundled subject01 walk made absurd in one way, in tmp_path: markers in metres
labelled mm, plate forces x 1e7, a leg's markers blanked, a foot that steps off the plates mid-stance.
Short windows keep every run at a second or two; every test is under a timeout.
"""

from __future__ import annotations

import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from helpers.timeouts import time_limit

import tlem
from tlem.analyses.scenario_file import load_scenarios
from tlem.analyses.scenarios import apply_scenario, segment_reach
from tlem.cli import main
from tlem.pipeline.gait import run_gait
from tlem.pipeline.settings import RunSettings
from tlem.stages import plausibility as pl

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
WALK = "subject01_walk1.trc"
GRF = "subject01_walk1_grf.mot"
MASS = 72.6


@pytest.fixture(autouse=True)
def under_a_time_limit():
    """Every test here under a timeout (120 s): a hang fails instead of blocking the suite."""
    with time_limit(120):
        yield


def _copy(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for name in (WALK, GRF, "subject01_walk1_grf.xml"):
        shutil.copy(EXAMPLE / name, folder / name)
    return folder / WALK


def _edit_trc(path: Path, edit) -> None:
    """Rewrite the data rows of a TRC: ``edit(fields, marker_names_row)`` -> fields."""
    lines = path.read_text().splitlines()
    names = lines[3].split("\t")
    rows = [("\t".join(edit(line.split("\t"), names)) if len(line.split("\t")) > 2 else line) for line in lines[6:]]
    path.write_text("\n".join(lines[:6] + rows) + "\n")


def _edit_mot(path: Path, edit) -> None:
    """Rewrite the data rows of a .mot: ``edit(fields, column_names)`` -> fields."""
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.strip() == "endheader")
    head = lines[k + 1].split("\t")
    rows = ["\t".join(edit(line.split("\t"), head)) for line in lines[k + 2 :]]
    path.write_text("\n".join(lines[: k + 2] + rows) + "\n")


def _blank(prefixes):
    def edit(fields, names):
        for c, name in enumerate(names):
            if any(name.startswith(p) for p in prefixes):
                fields[c : c + 3] = ["", "", ""]
        return fields

    return edit


def _run(trial, time_range=(0.6, 0.9)):
    return run_gait(
        trial, static=EXAMPLE / "subject01_static.trc", mass=MASS, height=1.80, time_range=time_range, progress=False
    )


# --- the runs ------------------------------------------------------------------------------------


def test_markers_in_metres_labelled_mm_are_an_error(tmp_path):
    """Units mm, values in m: every marker 1000x too close to the origin (the issue: 499 m RMS, hip 25,555 %BW)."""
    trial = _copy(tmp_path)
    _edit_trc(trial, lambda f, names: f[:2] + [f"{float(x) / 1000:.6f}" if x else x for x in f[2:]])
    with pytest.raises(tlem.TlemError) as error:
        _run(trial)
    # the units named (issue 28), at reading, not an IK residual or a scaling factor ("check the marker labels")
    assert str(trial) in str(error.value) and "values in metres labelled mm" in str(error.value), error.value


def test_plate_forces_times_1e7_are_an_error_naming_the_grf_file(tmp_path):
    trial = _copy(tmp_path)
    _edit_mot(
        tmp_path / GRF,
        lambda f, head: [str(float(x) * 1e7) if "force_v" in h else x for x, h in zip(f, head, strict=False)],
    )
    with pytest.raises(tlem.TlemError) as error:
        _run(trial)
    assert str(tmp_path / GRF) in str(error.value) and "times body weight" in str(error.value)


def test_a_leg_without_thigh_and_shank_markers_is_an_error(tmp_path):
    trial = _copy(tmp_path)
    _edit_trc(trial, _blank(["R.Thigh", "R.Shank", "R.Knee"]))
    with pytest.raises(tlem.TlemError) as error:
        _run(trial)
    assert "femur_r" in str(error.value) and "tibia_r" in str(error.value) and str(trial) in str(error.value)


def test_legs_losing_every_thigh_shank_and_foot_marker_halfway_are_warned(tmp_path):
    """Issue 28's corpus: every thigh, shank, heel and midfoot marker gone for the second half of the window.
    The segments have their three markers in the first half only (a median count rule let this pass with "marker
    gaps not filled", knee_r 620 %BW): each leg and each segment is named with the times."""
    trial = _copy(tmp_path)
    gone = _blank(["R.Thigh", "L.Thigh", "R.Shank", "L.Shank", "R.Heel", "L.Heel", "R.Midfoot", "L.Midfoot"])
    _edit_trc(trial, lambda f, names: gone(f, names) if float(f[1]) >= 0.75 else f)
    warnings = _run(trial).summary["warnings"]
    for side in ("right", "left"):
        leg = [w for w in warnings if w.startswith(f"the {side} leg has no femur")]
        assert len(leg) == 1 and "0.75-0.90 s" in leg[0] and "invented" in leg[0], warnings
    few = [w for w in warnings if w.startswith("segments with fewer than 3 markers")]
    assert len(few) == 1 and all(f"{s} (0.75-0.90 s)" in few[0] for s in ("femur_r", "tibia_l")), warnings


def test_a_segment_measured_in_some_frames_only_is_named():
    """A thigh with three markers in its first 12 of 30 frames and none after: fewer than three in most frames
    (a median rule missed it), named with the times."""
    marker_time = np.arange(30) / 50.0
    names = ["RTHI", "RKNE", "RHIP", "RTIB"]
    positions = np.ones((30, 4, 3))
    positions[12:, 0:3] = np.nan
    bodies = {"RTHI": "femur_r", "RKNE": "femur_r", "RHIP": "femur_r", "RTIB": "tibia_r"}
    found = pl.marker_findings(marker_time, marker_time, positions, names, bodies)
    few = [f for f in found if f.check == "segments_with_few_markers"]
    assert len(few) == 1 and "femur_r (0.24-0.58 s)" in few[0].message
    assert "tibia_r" not in few[0].message  # one marker throughout: never measured, not "lost" partway
    assert not [f for f in found if f.check == "leg_without_markers"]  # the shank's marker is there
    positions[12:, 3] = np.nan
    leg = [
        f
        for f in pl.marker_findings(marker_time, marker_time, positions, names, bodies)
        if f.check == "leg_without_markers"
    ]
    assert len(leg) == 1 and "right leg" in leg[0].message and "0.24-0.58 s (60 % of the frames)" in leg[0].message


def test_a_segment_without_markers_is_a_warning(tmp_path):
    trial = _copy(tmp_path)
    _edit_trc(trial, _blank(["R.Thigh"]))
    warnings = _run(trial).summary["warnings"]
    assert any("segments with no marker data" in w and "femur_r" in w for w in warnings)


def test_a_walk_off_the_plates_is_warned_on_the_terminal_and_in_the_summary(tmp_path, capsys):
    """The left foot leaves the plates mid-stance (forces zero from 1.5 s, the left stance runs to 2.02 s):
    the frames of left single support carry no measured load, the pelvis residual takes the body weight."""
    trial = _copy(tmp_path)

    def off(fields, head):
        if float(fields[0]) >= 1.5:
            return [
                "0" if h.startswith("1_ground_") and not h.startswith("1_ground_force_p") else x
                for x, h in zip(fields, head, strict=False)
            ]
        return fields

    _edit_mot(tmp_path / GRF, off)
    out = tmp_path / "out"
    status = main(
        [
            "run",
            str(trial),
            "--static",
            str(EXAMPLE / "subject01_static.trc"),
            "--mass",
            str(MASS),
            "--height",
            "1.8",
            "--time=1.45:1.8",
            "--grf",
            "plates",
            "--out",
            str(out),
        ]
    )  # auto would predict
    printed = capsys.readouterr().out
    assert status == 0
    import json

    warnings = json.loads((out / "summary.json").read_text())["warnings"]
    unsupported = [w for w in warnings if "body weight on the plates" in w]
    assert len(unsupported) == 1 and "1.50" in unsupported[0]
    assert any("pelvis residual" in w and "larger than body weight" in w for w in warnings)
    for w in unsupported:
        assert f"warning: {w}" in printed


def test_the_bundled_walk_passes_the_checks_that_bound_absurdity():
    """The bundled walk gives none of the warnings above; OpenSim's residual guidance (meant after RRA) is a note."""
    results = _run(EXAMPLE / WALK, (0.6, 1.0))
    checked = (
        "inverse kinematics residual",
        "no marker data",
        "times body weight",
        "on the plates",
        "contact forces",
        "load sharing not solved",
    )
    assert not [w for w in results.summary["warnings"] if any(c in w for c in checked)]
    assert not [w for w in results.summary["warnings"] if "pelvis residual" in w]
    assert [f["level"] for f in results.summary["plausibility"] if f["check"] == "pelvis_residuals"] == ["note"]
    assert results.summary["load_sharing"]["status_counts"] == {"solved": 2 * results.summary["trial"]["frames"]}


# --- the checks on their own ---------------------------------------------------------------------


def test_ik_thresholds():
    assert pl.ik_findings(None) == []
    assert pl.ik_findings(np.full(10, 0.009)) == []
    warn = pl.ik_findings(np.r_[np.full(9, 0.01), 0.03])
    assert [f.level for f in warn] == ["warning"] and "3.0 cm" in warn[0].message
    assert [f.level for f in pl.ik_findings(np.full(10, 0.2))] == ["error"]
    assert [f.level for f in pl.ik_findings(np.full(10, np.nan))] == ["error"]


def test_ground_reaction_thresholds():
    time = np.linspace(0, 1, 11)
    weight = MASS * pl.G
    walk = np.vstack([np.full(11, 0.6), np.full(11, 0.5)]) * weight
    assert pl.ground_findings(time, walk, MASS) == []
    assert [f.level for f in pl.ground_findings(time, walk * 50, MASS)] == ["error"]
    assert [f.check for f in pl.ground_findings(time, walk * 6, MASS)] == ["ground_reaction"]
    assert [f.check for f in pl.ground_findings(time, walk * 0.3, MASS)] == ["ground_reaction"]
    gap = walk.copy()
    gap[:, 4:7] = 0.0
    found = pl.ground_findings(time, gap, MASS)
    assert [f.check for f in found] == ["unsupported_frames"] and "0.40-0.60 s" in found[0].message


def test_contact_force_thresholds():
    time = np.linspace(0, 1, 5)
    weight = MASS * pl.G
    hip = np.zeros((5, 3))
    hip[:, 1] = -np.array([2.0, 3.0, 2.5, 2.0, 1.0]) * weight
    assert pl.contact_findings(time, {"hip_r": hip, "physeal_moment_r": hip * 100}, MASS) == []
    found = pl.contact_findings(time, {"hip_r": hip * 4, "knee_l": hip}, MASS)
    assert [f.level for f in found] == ["warning"] and "hip_r 1.2e+03 %BW at 0.25 s" in found[0].message
    assert "recording's edge" not in found[0].message
    at_end = pl.contact_findings(time, {"hip_r": hip * 4}, MASS, edges=(0.0, 1.0, 0.8))  # 0.25 s: within 0.8 of 1 s
    assert "at 0.25 s (at the recording's edge" in at_end[0].message
    lost = np.array([False, True, False, False, False])  # the peak's frame (0.25 s) where a segment is not measured
    assert (
        "at 0.25 s (where a segment is not measured)"
        in pl.contact_findings(time, {"hip_r": hip * 4}, MASS, None, lost)[0].message
    )
    assert [f.level for f in pl.contact_findings(time, {"knee_r": hip * 40}, MASS)] == ["error"]


def test_residual_and_sharing_findings():
    n = np.zeros((4, 3))
    assert pl.residual_findings(n + 20, n + 70, MASS) == []
    assert "force 30 N" in pl.residual_findings(n + 30, n, MASS)[0].message
    assert "moment 80 N·m" in pl.residual_findings(n, n + 80, MASS)[0].message
    # above the post-RRA guidance only: recorded, not printed; above body weight: printed
    assert [f.level for f in pl.residual_findings(n + 30, n, MASS)] == ["note"]
    assert pl.messages(pl.residual_findings(n + 30, n, MASS)) == []
    assert [f.level for f in pl.residual_findings(n + 1.1 * MASS * pl.G, n, MASS)] == ["warning"]
    # judged where the motion is measured: a gross residual only where a segment lost its markers is named, not judged
    time, lost = np.arange(4) * 0.1, np.array([False, False, True, True])
    gross = n.copy()
    gross[2:] = 3 * MASS * pl.G
    gross[:2] = 30.0
    (found,) = pl.residual_findings(gross, n, MASS, time, lost)
    assert found.level == "note" and "force 30 N" in found.message and "0.20-0.30 s" in found.message
    assert f"up to {3 * MASS * pl.G:.0f} N" in found.message
    quiet = gross.copy()
    quiet[:2] = 10.0  # nothing above the guidance where measured
    (found,) = pl.residual_findings(quiet, n, MASS, time, lost)
    assert found.level == "note" and found.message.startswith("pelvis residuals within")
    assert pl.residual_findings(n + 10.0, n, MASS, time, lost) == []  # nothing larger where unmeasured: nothing said
    assert [f.level for f in pl.residual_findings(gross, n, MASS, time, np.ones(4, bool))] == ["warning"]
    assert pl.sharing_findings({"solved": 8}, 4, 0) == []
    assert pl.sharing_findings({"solved": 6, "time_budget": 2}, 4, 2)[0].level == "warning"
    assert pl.sharing_findings({"not_finite": 8}, 4, 4)[0].level == "error"
    with pytest.raises(tlem.TlemError) as error:
        pl.raise_errors([pl.Finding("warning", "a", "w"), pl.Finding("error", "b", "bad", path="g.mot")], "t.trc")
    assert str(error.value) == "g.mot: bad"


# --- scenarios -----------------------------------------------------------------------------------


def test_scenario_point_100_m_away_is_refused_naming_file_and_key(tmp_path, tlem_model):
    file = tmp_path / "far.toml"
    file.write_text(
        '[[scenario]]\nname = "far"\n[[scenario.change]]\ntype = "transfer"\nmuscles = ["iliacus"]\n'
        'insertion = { segment = "femur", position = [100.0, 0.0, 0.0] }\n'
    )
    scenario = load_scenarios(file).scenarios[0]
    with pytest.raises(tlem.TlemError) as error:
        apply_scenario(tlem_model, scenario, RunSettings(), file)
    message = str(error.value)
    assert str(file) in message and "scenario[0].change[0].insertion" in message and "100 m" in message
    # the bound: a quarter beyond the farthest landmark or muscle point of the model (its largest bone)
    reach = segment_reach(tlem_model, tlem_model.muscles.mmodel)
    farthest = max(np.linalg.norm(p.position) for e in tlem_model.muscles.mmodel.elements for p in e.points)
    assert 1.25 * farthest <= reach < 1.0


def test_a_wrong_body_mass_is_told_by_the_plates():
    """40 frames of walking-like support (the two plates together carry the body's weight, 1.0 on average): the
    right mass passes; 62 % of it is named, with the mass the plates suggest."""
    time = np.linspace(0, 0.65, 40)
    weight = MASS * pl.G
    share = 0.5 + 0.5 * np.sin(np.linspace(0, np.pi, 40))
    walk = np.vstack([share, 1.0 - share]) * (1.0 + 0.15 * np.sin(np.linspace(0, 4 * np.pi, 40))) * weight
    assert pl.ground_findings(time, walk, MASS) == []
    found = pl.ground_findings(time, walk, 0.62 * MASS)
    assert [f.check for f in found] == ["body_mass"]
    assert f"about {MASS:.0f} kg" in found[0].message and f"{0.62 * MASS:g} kg" in found[0].message
    # a foot on ground the plates do not measure (40 % of the frames carry 30 % of the body; their mean over every
    # supported frame would be 0.72 and look like a wrong mass): left out of the check
    off = walk.copy()
    off[:, :16] *= 0.3
    assert all(f.check != "body_mass" for f in pl.ground_findings(time, off, MASS))


def test_a_segment_losing_markers_partway_is_named_with_the_times():
    """The pelvis has three markers in every frame but frames 10-14, where two are missing (as sample 03's ASIS
    markers from 2.28 s): the warning names the pelvis and the times; the thigh, with its three markers
    throughout, is not named."""
    marker_time = np.arange(30) / 50.0
    names = ["LASI", "RASI", "SACR", "RTHI", "RKNE", "RHIP"]
    positions = np.ones((30, 6, 3))
    positions[10:15, 0:2] = np.nan
    bodies = {
        "LASI": "pelvis",
        "RASI": "pelvis",
        "SACR": "pelvis",
        "RTHI": "femur_r",
        "RKNE": "femur_r",
        "RHIP": "femur_r",
    }
    found = pl.marker_findings(marker_time, marker_time, positions, names, bodies)
    assert [f.check for f in found] == ["segments_with_few_markers"]
    assert "pelvis (0.20-0.28 s)" in found[0].message and "femur_r" not in found[0].message
    positions[10:15, 0:2] = 1.0
    assert pl.marker_findings(marker_time, marker_time, positions, names, bodies) == []
