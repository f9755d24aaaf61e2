"""The arguments of :func:`tlem.pipeline.gait.run_gait` and :func:`tlem.pipeline.ik.run_ik` checked before anything
is read (issue 16): a TlemError of one line naming the argument and its value, never a numpy or Python error later."""

from __future__ import annotations

import math
import numbers
import os

from tlem.errors import TlemError
from tlem.io.trial import Trial
from tlem.io.trial_check import check_trial
from tlem.model.build import TlemModel
from tlem.model.load import check_body
from tlem.pipeline.settings import RunSettings


def check_run_arguments(trial_path, *, static, mass, height, markerset, coordinates, grf, settings, time_range):
    """A TlemError for any argument of :func:`run_gait` of the wrong kind, before anything is read; returns
    ``time_range`` as (start, end) floats (or None)."""
    if trial_path is None:
        raise TlemError("run_gait: no trial given")
    for name, value in (("trial", trial_path), ("static", static)):
        if value is not None and not isinstance(value, (str, os.PathLike, Trial)):
            raise TlemError(
                f"run_gait: {name} must be a file name (str or Path) or a tlem.io.trial.Trial, got {value!r}"
            )
        if isinstance(value, Trial):
            check_lab_trial(value, name, "run_gait")
    for name, value in (("coordinates", coordinates), ("grf", grf), ("markerset", markerset)):
        if value is not None and not isinstance(value, (str, os.PathLike)):
            raise TlemError(f"run_gait: {name} must be a file name (str or Path), got {value!r}")
    if isinstance(trial_path, Trial):
        trial_path = trial_path.path  # the errors name its file (none for a trial built in Python)
    if not isinstance(settings, RunSettings):
        raise TlemError(
            f"run_gait: settings must be a tlem.pipeline.settings.RunSettings, got {settings!r} "
            f"(e.g. RunSettings(criterion='energy'))"
        )
    check_body(mass, height, trial_path)
    return check_time_range(time_range, "run_gait", trial_path)


def check_lab_trial(trial: Trial, name: str, command: str) -> Trial:
    """``trial`` checked (:func:`tlem.io.trial_check.check_trial`: its arrays as float arrays), or a TlemError unless
    it (the argument ``name`` of ``command``) is a lab-frame Trial whose fields are what its type documents."""
    if trial.frame != "lab":
        raise TlemError(
            f"{command}: the {name} Trial is in the {trial.frame!r} frame; give it in the lab frame (as read or built), "
            f"the run prepares it"
        )
    return check_trial(trial, name)


def check_time_range(time_range, command: str, path=None, *, open_ends: bool = False):
    """``time_range`` as (start, end) floats, None for None, or a TlemError naming ``command``: two finite numbers of
    seconds, the end after the start; with ``open_ends`` either may be None (an open side, returned as None)."""
    if time_range is None:
        return None
    if (
        isinstance(time_range, (str, bytes))
        or not hasattr(time_range, "__len__")
        or len(time_range) != 2
        or not all((open_ends and t is None) or _finite(t) for t in time_range)
    ):
        open_side = " (either may be None: an open side)" if open_ends else ""
        raise TlemError(f"{command}: time_range must be (start, end) in seconds{open_side}, got {time_range!r}", path)
    start, end = (None if t is None else float(t) for t in time_range)
    if start is not None and end is not None and end <= start:
        raise TlemError(f"{command}: time_range end must be after its start, got {time_range!r}", path)
    return start, end


def _finite(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def check_ik_arguments(
    trial,
    model,
    *,
    markerset,
    weights,
    ik_setup,
    time_range,
    locked_deg,
    limit_margin_deg,
    marker_cutoff_hz,
    max_iterations,
    flag_mm,
    progress,
):
    """A TlemError for any argument of :func:`tlem.pipeline.ik.run_ik` of the wrong kind, before anything is read;
    returns (trial, time_range, weights, locked_deg): a Trial checked (:func:`check_lab_trial`), ``time_range`` as
    (start, end) with None for an open side (None: both open), the two mappings as dicts of floats."""
    if not isinstance(trial, (str, os.PathLike, Trial)):
        raise TlemError(f"run_ik: trial must be a file name (str or Path) or a tlem.io.trial.Trial, got {trial!r:.80}")
    if isinstance(trial, Trial):
        trial = check_lab_trial(trial, "trial", "run_ik")
    path = trial.path if isinstance(trial, Trial) else trial
    if not isinstance(model, (str, os.PathLike, TlemModel)):
        raise TlemError(f"run_ik: model must be a `tlem scale` folder (str or Path) or a TlemModel, got {model!r:.80}")
    for name, value in (("markerset", markerset), ("ik_setup", ik_setup)):
        if value is not None and not isinstance(value, (str, os.PathLike)):
            raise TlemError(f"run_ik: {name} must be a name or file name (str or Path), got {value!r}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, numbers.Integral) or max_iterations < 1:
        raise TlemError(
            f"run_ik: max_iterations must be a whole number >= 1 (Gauss-Newton steps per frame), got {max_iterations!r}"
        )
    if not _finite(marker_cutoff_hz) or marker_cutoff_hz < 0:
        raise TlemError(
            f"run_ik: marker_cutoff_hz must be a frequency >= 0 Hz (0: no filter), got {marker_cutoff_hz!r}"
        )
    for name, value in (("limit_margin_deg", limit_margin_deg), ("flag_mm", flag_mm)):
        if not _finite(value):
            raise TlemError(f"run_ik: {name} must be a finite number, got {value!r}")
    if progress is not None and not callable(progress):
        raise TlemError(f"run_ik: progress must be None or a function progress(i, n), got {progress!r}")
    time_range = check_time_range((None, None) if time_range is None else time_range, "run_ik", path, open_ends=True)
    weights = _numbers_by_name(weights, "weights", "marker -> weight (>= 0, 0 leaves it out)", 0.0)
    locked = _numbers_by_name(locked_deg, "locked_deg", "coordinate -> value held in degrees", None)
    return trial, time_range, weights, locked


def _numbers_by_name(mapping, name: str, what: str, least: float | None) -> dict[str, float]:
    """``mapping`` (None: empty) as a dict of str -> float, or a TlemError naming the argument ``name``."""
    if mapping is None:
        return {}
    if not hasattr(mapping, "items") or not callable(mapping.items):
        raise TlemError(f"run_ik: {name} must be a dict {what}, got {mapping!r:.80}")
    for key, value in mapping.items():
        if not isinstance(key, str) or not _finite(value) or (least is not None and value < least):
            raise TlemError(f"run_ik: {name} must be a dict {what}, got {key!r}: {value!r}")
    return {key: float(value) for key, value in mapping.items()}
