"""The Python API's arguments refused at the door: a Trial built in Python (``run_gait``, ``run_ik``) and run_ik's
options of the wrong kind are one TlemError naming the field or argument and its value, before anything is computed
(they were numpy AxisErrors, IndexErrors, KeyErrors, or runs on misassigned marker columns)."""

from __future__ import annotations

import dataclasses
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

import tlem
from tlem.errors import TlemError
from tlem.io.prepare import prepare
from tlem.io.read import read_trial
from tlem.io.trial_check import check_trial
from tlem.pipeline import ik as ik_stages
from tlem.pipeline import motion as motion_stages
from tlem.pipeline.motion import as_trial

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
WALK = EXAMPLE / "subject01_walk1.trc"
STATIC = EXAMPLE / "subject01_static.trc"


def _not_reached(*args, **kwargs):
    raise AssertionError("the computation started although the arguments are wrong")


@pytest.fixture(scope="module")
def walk():
    return read_trial(WALK)


def with_markers(trial, **fields):
    return dataclasses.replace(trial, markers=dataclasses.replace(trial.markers, **fields))


def flat_positions(t):
    return with_markers(t, positions=t.markers.positions.reshape(len(t.markers.time), -1))


def short_time(t):
    return with_markers(t, time=t.markers.time[:-5])


def one_name_short(t):
    return with_markers(t, names=t.markers.names[:-1])


def duplicate_name(t):
    return with_markers(t, names=(t.markers.names[1],) + t.markers.names[1:])


def side_letters(t):
    return dataclasses.replace(
        t, plates=tuple(dataclasses.replace(p, side={"right": "r", "left": "l"}[p.side]) for p in t.plates)
    )


def decreasing_time(t):
    return with_markers(t, time=t.markers.time[::-1].copy())


def words_in_positions(t):
    return with_markers(t, positions=np.full(t.markers.positions.shape, "x"))


BAD_TRIALS = [
    (flat_positions, ["Markers.positions", "(n, m, 3) = (151, 41, 3)", "(151, 123)"]),
    (short_time, ["Markers.positions has 151 samples", "Markers.time has 146"]),
    (one_name_short, ["Markers.names has 40 names", "41 marker columns"]),
    (duplicate_name, ["Markers.names", "duplicate marker labels", "L.ASIS"]),
    (side_letters, ["side must be 'right', 'left' or None", "'r'"]),
    (decreasing_time, ["Markers.time must increase"]),
    (words_in_positions, ["Markers.positions must be an array", "numbers"]),
]


@pytest.mark.parametrize("make, words", BAD_TRIALS, ids=[f.__name__ for f, _ in BAD_TRIALS])
def test_run_gait_refuses_a_malformed_trial_before_computing(walk, make, words, monkeypatch):
    monkeypatch.setattr(motion_stages, "prepare", _not_reached)
    monkeypatch.setattr(motion_stages, "read_trial", _not_reached)
    with pytest.raises(TlemError) as error:
        tlem.run_gait(make(walk), static=STATIC, mass=72.6, height=1.8, time_range=(0.8, 1.0), progress=False)
    message = str(error.value)
    assert "trial: " in message and len(message.splitlines()) == 1, message
    for w in words:
        assert w in message, message


def test_a_malformed_static_trial_is_named_static(walk, monkeypatch):
    monkeypatch.setattr(motion_stages, "prepare", _not_reached)
    with pytest.raises(TlemError, match=r"static: Markers.names has 40 names"):
        tlem.run_gait(WALK, static=one_name_short(walk), mass=72.6, progress=False)


def test_lists_are_taken_for_the_arrays(walk):
    """The types' arrays given as lists: converted (run_gait's as_trial), and the trial prepares as the original."""
    m = walk.markers
    listed = with_markers(walk, time=m.time.tolist(), positions=m.positions.tolist(), names=list(m.names))
    plate = walk.plates[0]
    listed = dataclasses.replace(
        listed, plates=(dataclasses.replace(plate, force=plate.force.tolist()), *walk.plates[1:])
    )
    checked = as_trial(listed)
    assert isinstance(checked.markers.positions, np.ndarray) and checked.markers.positions.shape == (151, 41, 3)
    assert isinstance(checked.markers.names, tuple) and isinstance(checked.plates[0].force, np.ndarray)
    np.testing.assert_array_equal(prepare(checked).markers.positions, prepare(walk).markers.positions)


def test_an_empty_duplicate_column_is_dropped_as_the_readers_do(walk):
    m = walk.markers
    empty = np.full((len(m.time), 1, 3), np.nan)
    doubled = with_markers(walk, names=(*m.names, m.names[0]), positions=np.concatenate([m.positions, empty], axis=1))
    checked = check_trial(doubled)
    assert checked.markers.names == m.names and checked.markers.positions.shape == m.positions.shape
    assert any(m.names[0] in w and "2 columns" in w for w in checked.warnings)
    unchanged = check_trial(walk)  # a trial as read passes as it is
    assert unchanged.markers.names == m.names and unchanged.warnings == walk.warnings
    np.testing.assert_array_equal(unchanged.markers.positions, m.positions)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"time_range": "0.5:0.7"}, ["run_ik: time_range must be (start, end)", "'0.5:0.7'"]),
        ({"time_range": (0.7, 0.5)}, ["run_ik: time_range end must be after its start", "(0.7, 0.5)"]),
        ({"time_range": (0.5, float("nan"))}, ["run_ik: time_range"]),
        ({"max_iterations": "30"}, ["run_ik: max_iterations must be a whole number", "'30'"]),
        ({"max_iterations": 0}, ["run_ik: max_iterations", ">= 1", "0"]),
        ({"marker_cutoff_hz": "6"}, ["run_ik: marker_cutoff_hz must be a frequency", "'6'"]),
        ({"marker_cutoff_hz": -1.0}, ["run_ik: marker_cutoff_hz", "-1.0"]),
        ({"weights": ["R.Heel"]}, ["run_ik: weights must be a dict", "['R.Heel']"]),
        ({"weights": {"R.Heel": -1}}, ["run_ik: weights", "'R.Heel': -1"]),
        ({"locked_deg": {"knee_angle_r": "30"}}, ["run_ik: locked_deg must be a dict", "'knee_angle_r': '30'"]),
        ({"progress": 5}, ["run_ik: progress"]),
    ],
)
def test_run_ik_refuses_bad_arguments_before_reading(kwargs, words, monkeypatch):
    monkeypatch.setattr(ik_stages, "read_trial", _not_reached)
    monkeypatch.setattr(ik_stages, "load_model", _not_reached)
    with pytest.raises(TlemError) as error:
        tlem.run_ik(WALK, "no-model-needed", **kwargs)
    message = str(error.value)
    assert len(message.splitlines()) == 1, message
    for w in words:
        assert w in message, message


def test_run_ik_reversed_range_is_run_gait_s_message(monkeypatch):
    monkeypatch.setattr(ik_stages, "read_trial", _not_reached)
    with pytest.raises(TlemError) as ik_error:
        tlem.run_ik(WALK, "no-model-needed", time_range=(0.7, 0.5))
    with pytest.raises(TlemError) as gait_error:
        tlem.run_gait(WALK, mass=72.6, time_range=(0.7, 0.5), progress=False)
    assert ik_error.value.message.replace("run_ik", "run_gait") == gait_error.value.message


def test_run_ik_refuses_a_malformed_trial(walk, monkeypatch):
    monkeypatch.setattr(ik_stages, "load_model", _not_reached)
    with pytest.raises(TlemError, match=r"trial: ForcePlate .*side must be"):
        tlem.run_ik(side_letters(walk), "no-model-needed")
    with pytest.raises(TlemError, match=r"run_ik: trial must be a file name .* or a tlem.io.trial.Trial"):
        tlem.run_ik(42, "no-model-needed")


def test_a_coordinates_model_without_coordinates_is_refused():
    """`run_gait(..., coordinates_model="gait2392")` without `coordinates` was accepted and ignored."""
    from tlem.pipeline.settings import GaitSettings

    with pytest.raises(TlemError, match="coordinates_model names the model of a coordinates file"):
        GaitSettings(coordinates_model="gait2392")
    assert GaitSettings(coordinates="ik.mot", coordinates_model="gait2392").coordinates_model == "gait2392"
