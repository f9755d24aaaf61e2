"""Coordinates of OpenSim models to tlem's (tlem.stages.coordinates_import), and `--coordinates` in the run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import tlem
from tlem.errors import TlemError
from tlem.model.build import build_model
from tlem.stages.coordinates_import import read_coordinates

EXAMPLES = Path(tlem.__file__).parent / "data" / "examples" / "opensim-subject01"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "data" / "gait" / "opensim-subject01"
REFERENCE = SHARED / "reference" / "subject01_walk1_ik.mot"

LEG = ("hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle", "subtalar_angle")
PELVIS = ("pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz")
LUMBAR = ("lumbar_extension", "lumbar_bending", "lumbar_rotation")


@pytest.fixture(scope="module")
def model():
    return build_model(72.6, 1.80)


def write_mot(path: Path, columns: dict, degrees=True, header=()) -> Path:
    names = list(columns)
    n = len(next(iter(columns.values())))
    lines = [
        "Coordinates",
        "version=1",
        f"nRows={n}",
        f"nColumns={len(names) + 1}",
        f"inDegrees={'yes' if degrees else 'no'}",
        *header,
        "endheader",
        "\t".join(["time", *names]),
    ]
    for i in range(n):
        lines.append("\t".join([f"{0.01 * i:.3f}", *(f"{columns[c][i]:.6f}" for c in names)]))
    path.write_text("\n".join(lines) + "\n")
    return path


def walking_knee(n=20):
    return 5.0 + 55.0 * np.sin(np.linspace(0, np.pi, n)) ** 2  # deg, flexion positive


def columns(knee_sign: float, extra=(), n=20):
    out = {c: np.full(n, 2.0) for c in PELVIS + LUMBAR}
    out["pelvis_ty"] = np.full(n, 0.95)
    for side in "rl":
        for c in LEG:
            out[f"{c}_{side}"] = np.full(n, 3.0)
        out[f"knee_angle_{side}"] = knee_sign * walking_knee(n)
    for c in extra:
        out[c] = np.zeros(n)
    return out


def test_gait2392_knee_is_negated_and_mtp_dropped(tmp_path, model):
    path = write_mot(tmp_path / "ik.mot", columns(-1.0, ("mtp_angle_r", "mtp_angle_l")))
    time, values, note = read_coordinates(path, model)
    k = model.coordinate_names.index("knee_angle_r")
    np.testing.assert_allclose(np.degrees(values[:, k]), walking_knee(), atol=1e-5)
    h = model.coordinate_names.index("hip_flexion_r")
    np.testing.assert_allclose(np.degrees(values[:, h]), 3.0, atol=1e-5)  # same sign in both
    assert note["model"] == "gait2392" and note["sign_changes"] == ["knee_angle_l", "knee_angle_r"]
    assert note["dropped"] == ["mtp_angle_r", "mtp_angle_l"] and note["dropped_unknown"] == []


def test_tlem_and_rajagopal_knees_are_kept(tmp_path, model):
    k = model.coordinate_names.index("knee_angle_l")
    _, values, note = read_coordinates(write_mot(tmp_path / "tlem.mot", columns(1.0)), model)
    assert note["model"] == "tlem"
    np.testing.assert_allclose(np.degrees(values[:, k]), walking_knee(), atol=1e-5)
    raj = columns(1.0, ("knee_angle_r_beta", "knee_angle_l_beta", "mtp_angle_r", "arm_flex_r", "wrist_flex_r"))
    _, values, note = read_coordinates(write_mot(tmp_path / "raj.mot", raj), model)
    assert note["model"] == "rajagopal2015" and note["sign_changes"] == []
    np.testing.assert_allclose(np.degrees(values[:, k]), walking_knee(), atol=1e-5)
    ham = columns(-1.0, ("mtp_angle_r", "arm_flex_r", "elbow_flex_r", "pro_sup_r"))
    _, values, note = read_coordinates(write_mot(tmp_path / "ham.mot", ham), model)
    assert note["model"] == "hamner2010"
    np.testing.assert_allclose(np.degrees(values[:, k]), walking_knee(), atol=1e-5)


def test_an_unknown_convention_is_refused(tmp_path, model):
    path = write_mot(tmp_path / "other.mot", columns(1.0, ("flexion_knee_x", "foo_angle")))
    with pytest.raises(TlemError, match="not recognised.*--coordinates-model") as error:
        read_coordinates(path, model)
    assert error.value.path == path
    with pytest.raises(TlemError, match="'anybody' is not a model"):
        read_coordinates(path, model, "anybody")
    # named, it converts: the extra columns are dropped
    _, _, note = read_coordinates(path, model, "tlem")
    assert note["dropped_unknown"] == ["flexion_knee_x", "foo_angle"]


def test_a_knee_sign_that_contradicts_the_model_is_refused(tmp_path, model):
    # a tlem-signed knee declared as gait2392 would come in hyperextended: refused, not analysed
    path = write_mot(tmp_path / "wrong.mot", columns(1.0))
    with pytest.raises(TlemError, match="knee_angle_r converted as OpenSim gait2392.*hyperextended"):
        read_coordinates(path, model, "gait2392")
    # a gait2392 file without its mtp columns looks like tlem's names: the knee check refuses it
    with pytest.raises(TlemError, match="knee sign"):
        read_coordinates(write_mot(tmp_path / "no_mtp.mot", columns(-1.0)), model)


@pytest.mark.skipif(not REFERENCE.exists(), reason="../shared not present")
def test_opensim_reference_coordinates_give_tlems_own_knee_and_hip():
    """``--coordinates subject01_walk1_ik.mot`` (gait2392, knee negative in flexion, 0.5-4.0 s) against tlem's own
    IK of the same trial: knee within a few degrees, hip flexion up to the constant offset between the two
    models' pelvis and femur frames, and only the 0.5-2.5 s of the ground reactions analysed."""
    from tlem.pipeline.gait import prepare_motion  # the pipeline layer, only for this end-to-end check

    trial, static = EXAMPLES / "subject01_walk1.trc", EXAMPLES / "subject01_static.trc"
    given = prepare_motion(trial, static=static, mass=72.6, height=1.80, coordinates=REFERENCE)
    own = prepare_motion(trial, static=static, mass=72.6, height=1.80)
    assert given.time[0] == pytest.approx(0.5) and given.time[-1] == pytest.approx(2.5, abs=1e-6)
    assert any("analysed only 0.50–2.50" in w for w in given.warnings)
    # a --time window inside the span both exist in is analysed as asked: nothing to warn of
    window = prepare_motion(trial, static=static, mass=72.6, height=1.80, coordinates=REFERENCE, time_range=(0.6, 1.6))
    assert not any("where both exist" in w for w in window.warnings)
    wider = prepare_motion(trial, static=static, mass=72.6, height=1.80, coordinates=REFERENCE, time_range=(0.6, 3.0))
    assert any("analysed only 0.60–2.50" in w for w in wider.warnings)
    names = list(given.model.coordinate_names)
    for side in "rl":
        for c, rms_max, offset_max in (
            ("knee_angle", 3.0, 2.0),
            ("hip_adduction", 3.0, 2.0),
            ("hip_flexion", 2.0, 7.0),
        ):
            j = names.index(f"{c}_{side}")
            a = np.degrees(given.dynamics.coordinates[:, j])
            b = np.interp(given.time, own.time, np.degrees(own.dynamics.coordinates[:, j]))
            d = a - b
            assert abs(d.mean()) < offset_max, (c, side, d.mean())
            assert np.sqrt(np.mean((d - d.mean()) ** 2)) < rms_max, (c, side)
