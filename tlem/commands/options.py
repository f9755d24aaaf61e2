"""Command-line values shared by several commands (parsed into plain data, with clear errors)."""

from __future__ import annotations

import numpy as np

from tlem.errors import TlemError


def marker_weights(items) -> dict[str, float]:
    """``["R.Heel=2", "L.Toe.Med=0"]`` (repeated ``--weight NAME=W``) -> ``{"R.Heel": 2.0, ...}``."""
    out = {}
    for item in items or []:
        name, sep, value = item.rpartition("=")
        try:
            weight = float(value)
        except ValueError:
            weight = np.nan
        if not sep or not name or not (np.isfinite(weight) and weight >= 0):
            raise TlemError(f"--weight expects MARKER=W with W a number >= 0 (0 leaves the marker out), got {item!r}")
        out[name] = weight
    return out


WEIGHT_HELP = ("set a marker's inverse-kinematics weight, e.g. --weight R.Heel=2 (default: the marker set's, 1 for "
               "most markers); 0 leaves the marker out; repeatable")
