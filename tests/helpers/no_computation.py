"""Fail a test when a command starts computing: for the checks that must come before (the output folder, the
options). One place for the entry points patched, and for how (tests/test_output_safety.py,
tests/test_batch_folders.py)."""

from __future__ import annotations

import importlib
import pkgutil
import sys

import tlem


def computation_started(*args, **kwargs):
    raise AssertionError("the computation started before the output folder was checked")


def forbid_computation(monkeypatch, *extra) -> None:
    """Patch every expensive entry point of the folder-writing commands, and ``extra`` ((module, name) pairs), with
    :func:`computation_started`. Every tlem module is imported first, and each of its names bound to an entry point
    is patched too: a module first imported while the patch holds would keep the fake for the rest of the session
    (its ``from ... import`` binds what it finds) and fail other tests' runs."""
    for found in pkgutil.walk_packages(tlem.__path__, "tlem."):
        if not found.name.startswith(("tlem.viewer", "tlem.__main__")):
            importlib.import_module(found.name)
    entry_points = (
        (sys.modules["tlem.pipeline.gait"], "run_gait"),
        (sys.modules["tlem.pipeline.gait"], "prepare_motion"),
        (sys.modules["tlem.stages.calibration"], "scale_model"),
        (sys.modules["tlem.io.read"], "read_trial"),
        (tlem, "load_model"),
        (sys.modules["tlem.analyses.strength"], "strength_curve"),
        *extra,
    )
    for module, name in entry_points:
        original = getattr(module, name)
        for loaded in [m for key, m in sys.modules.items() if key.startswith("tlem")]:
            if getattr(loaded, name, None) is original:
                monkeypatch.setattr(loaded, name, computation_started)
