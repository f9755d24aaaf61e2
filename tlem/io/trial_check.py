"""The check of a :class:`tlem.io.trial.Trial` built in Python, before anything computes on it.

The readers build their trials right (one name per marker column, the time bases of their arrays, the side words);
a Trial given to :func:`tlem.run_gait` or :func:`tlem.run_ik` as a value gets the same guarantees here: every
field of the kind its dataclass documents, or one :class:`tlem.errors.TlemError` naming the field, the value and
what it must be (a numpy error deep in a stage, or a silently misread column, otherwise). Lists (or any array-like
of numbers) are taken for the arrays and come back as float arrays.

>>> trial = check_trial(Trial(sources=(), markers=Markers(("RHEE",), [0.0, 0.01], [[[0, 0, 0]], [[0, 0, 0]]])))
>>> trial.markers.positions.shape
(2, 1, 3)
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from tlem.errors import TlemError
from tlem.io.trial import SIDES, Event, ForcePlate, Markers, Table, Trial, unique_marker_columns

__all__ = ["check_trial"]


def check_trial(trial, what: str = "trial") -> Trial:
    """``trial`` with its arrays as float arrays, or a TlemError (``what``: the argument's name, ``trial`` or
    ``static``, put in front of the message) naming the first field that is not what :class:`Trial` and its parts
    document: the shapes (``Markers.positions`` (n, m, 3) for n ``Markers.time`` samples and m ``Markers.names``),
    increasing finite times, one column per marker name (the readers' rule, :func:`unique_marker_columns`: an empty
    second column of a name is dropped with a warning), plate sides ``"right"``/``"left"``/None."""
    if not isinstance(trial, Trial):
        raise TlemError(f"{what} must be a tlem.io.trial.Trial, got {type(trial).__name__}")

    def bad(message: str) -> TlemError:
        return TlemError(f"{what}: {message}", path)

    sources = trial.sources
    if isinstance(sources, (str, os.PathLike)) or not isinstance(sources, (tuple, list)):
        raise TlemError(f"{what}: Trial.sources must be a tuple of file paths (or empty), got {sources!r}")
    if not all(isinstance(s, (str, os.PathLike)) for s in sources):
        raise TlemError(f"{what}: Trial.sources must hold file paths (str or Path), got {sources!r}")
    sources = tuple(Path(s) for s in sources)
    path = sources[0] if sources else None
    markers, warnings = _markers(trial.markers, bad)
    plates = tuple(_plate(p, k, bad) for k, p in enumerate(_items(trial.plates, "Trial.plates", ForcePlate, bad)))
    analogs, angles = _table(trial.analogs, "Trial.analogs", bad), _table(trial.angles, "Trial.angles", bad)
    events = _items(trial.events, "Trial.events", Event, bad)
    for event in events:
        if event.side not in (*SIDES, None):
            raise bad(f"Event {event.name!r}: side must be 'right', 'left' or None, got {event.side!r}")
        if not _real(event.time):
            raise bad(f"Event {event.name!r}: time must be a finite number of seconds, got {event.time!r}")
    for name in ("subject", "metadata"):
        if not isinstance(getattr(trial, name), dict):
            raise bad(f"Trial.{name} must be a dict, got {getattr(trial, name)!r}")
    return replace(
        trial,
        sources=sources,
        markers=markers,
        plates=plates,
        analogs=analogs,
        angles=angles,
        events=events,
        warnings=tuple(trial.warnings) + tuple(warnings),
    )


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _items(values, field: str, kind: type, bad) -> tuple:
    """``values`` as a tuple of ``kind`` objects."""
    if not isinstance(values, (tuple, list)) or not all(isinstance(v, kind) for v in values):
        raise bad(f"{field} must be a tuple of tlem.io.trial.{kind.__name__}, got {values!r:.80}")
    return tuple(values)


def _array(value, field: str, form: str, ndim: int, last: int | None, bad) -> np.ndarray:
    """``value`` as a float array of ``ndim`` axes (the last of ``last`` entries when given); ``form`` e.g.
    ``"(n, 3)"`` words the message."""
    try:
        array = np.asarray(value)
    except ValueError:  # ragged nested lists
        raise bad(f"{field} must be an array {form} of numbers, got nested lists of unequal lengths") from None
    if array.dtype.kind not in "iuf":
        raise bad(f"{field} must be an array {form} of numbers, got {type(value).__name__} of {array.dtype}")
    if array.ndim != ndim or (last is not None and array.shape[-1] != last):
        raise bad(f"{field} must be an array {form}, got shape {array.shape}")
    return array.astype(float)


def _time(value, field: str, bad) -> np.ndarray:
    time = _array(value, field, "(n,) of seconds", 1, None, bad)
    if time.size == 0:
        raise bad(f"{field} has no samples")
    if not np.isfinite(time).all():
        raise bad(f"{field} has missing or infinite values")
    if time.size > 1 and not (np.diff(time) > 0).all():
        k = int(np.argmax(np.diff(time) <= 0))
        raise bad(f"{field} must increase, but goes from {time[k]:g} s to {time[k + 1]:g} s at sample {k + 1}")
    return time


def _same_length(n: int, field: str, array: np.ndarray, time_field: str, bad) -> None:
    if array.shape[0] != n:
        raise bad(f"{field} has {array.shape[0]} samples (its first axis) but {time_field} has {n}")


def _names(names, field: str, bad) -> tuple[str, ...]:
    if isinstance(names, str) or not isinstance(names, (tuple, list)) or not all(isinstance(n, str) for n in names):
        raise bad(f"{field} must be a tuple of str, got {names!r:.80}")
    return tuple(names)


def _markers(markers, bad) -> tuple[Markers | None, list[str]]:
    if markers is None:
        return None, []
    if not isinstance(markers, Markers):
        raise bad(f"Trial.markers must be a tlem.io.trial.Markers or None, got {type(markers).__name__}")
    time = _time(markers.time, "Markers.time", bad)
    names = _names(markers.names, "Markers.names", bad)
    form = f"(n, m, 3) = ({time.size}, {len(names)}, 3) (n Markers.time samples, m Markers.names, x y z)"
    positions = _array(markers.positions, "Markers.positions", form, 3, 3, bad)
    _same_length(time.size, "Markers.positions", positions, "Markers.time", bad)
    if positions.shape[1] != len(names):
        raise bad(
            f"Markers.names has {len(names)} names but Markers.positions has {positions.shape[1]} marker columns "
            f"(its second axis, shape {positions.shape}): one name per column"
        )
    if np.isinf(positions).any():
        raise bad("Markers.positions has infinite values (NaN marks a missing marker)")
    try:
        names, positions, warnings = unique_marker_columns(names, positions)
    except TlemError as error:
        raise bad(f"Markers.names: {error.message}") from None
    return Markers(names, time, positions), [f"Markers.names: {w}" for w in warnings]


def _plate(plate: ForcePlate, k: int, bad) -> ForcePlate:
    label = f"ForcePlate {plate.name!r}" if isinstance(plate.name, str) else f"plate {k + 1}"
    if not isinstance(plate.name, str):
        raise bad(f"{label}: name must be a str, got {plate.name!r}")
    if plate.side not in (*SIDES, None):
        raise bad(f"{label}: side must be 'right', 'left' or None (foot unknown), got {plate.side!r}")
    time = _time(plate.time, f"{label}: time", bad)
    arrays = {}
    for name in ("force", "moment", "cop", "free_moment"):
        arrays[name] = _array(getattr(plate, name), f"{label}: {name}", "(n, 3)", 2, 3, bad)
        _same_length(time.size, f"{label}: {name}", arrays[name], "its time", bad)
    for name in ("origin", "normal"):
        arrays[name] = _array(getattr(plate, name), f"{label}: {name}", "(3,)", 1, 3, bad)
    if not abs(np.linalg.norm(arrays["normal"]) - 1.0) < 1e-3:
        raise bad(f"{label}: normal must be a unit vector (pointing up), got {arrays['normal'].tolist()}")
    if not _real(plate.surface_height):
        raise bad(f"{label}: surface_height must be a finite number of metres, got {plate.surface_height!r}")
    corners = plate.corners
    if corners is not None:
        corners = _array(corners, f"{label}: corners", "(4, 3) or None", 2, 3, bad)
        if corners.shape[0] != 4:
            raise bad(f"{label}: corners must be an array (4, 3) or None, got shape {corners.shape}")
    if not isinstance(plate.metadata, dict):
        raise bad(f"{label}: metadata must be a dict, got {plate.metadata!r}")
    return replace(plate, time=time, corners=corners, surface_height=float(plate.surface_height), **arrays)


def _table(table, field: str, bad) -> Table | None:
    if table is None:
        return None
    if not isinstance(table, Table):
        raise bad(f"{field} must be a tlem.io.trial.Table or None, got {type(table).__name__}")
    time = _time(table.time, f"{field}.time", bad)
    names = _names(table.names, f"{field}.names", bad)
    units = _names(table.units, f"{field}.units", bad)
    values = _array(table.values, f"{field}.values", "(n, k) (n samples, k channels)", 2, None, bad)
    _same_length(time.size, f"{field}.values", values, f"{field}.time", bad)
    if not values.shape[1] == len(names) == len(units):
        raise bad(
            f"{field} has {len(names)} names and {len(units)} units for {values.shape[1]} columns of values "
            f"(shape {values.shape}): one name and one unit per column"
        )
    return Table(names, time, values, units)
