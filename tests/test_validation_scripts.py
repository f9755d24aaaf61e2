"""The validation pages' scripts: one command runs them by name (scripts/validate.py), each page a ``main(argv)``
with the shared opening (scripts/validation_page.py)."""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _validate_module():
    spec = importlib.util.spec_from_file_location("validate_pages_command", SCRIPTS / "validate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _main(path: Path) -> ast.FunctionDef:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main")


@pytest.mark.parametrize("path", sorted(SCRIPTS.glob("validate_*.py")), ids=lambda p: p.stem)
def test_every_page_is_a_function_of_its_arguments_with_the_shared_opening(path):
    main = _main(path)
    assert [a.arg for a in main.args.args] == ["argv"], f"{path.name}: main(argv=None), so scripts/validate.py runs it"
    calls = {n.func.id for n in ast.walk(main) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
    if path.stem.removeprefix("validate_") not in _validate_module().PAGE_FILE_OPTION:
        assert "page_arguments" in calls, f"{path.name}: the options through validation_page.page_arguments"


def test_the_command_lists_every_page_and_refuses_an_unknown_one(capsys):
    validate = _validate_module()
    assert validate.main(["--list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == sorted(p.stem.removeprefix("validate_") for p in SCRIPTS.glob("validate_*.py"))
    with pytest.raises(SystemExit) as exit_:
        validate.main(["moment_arm"])
    assert exit_.value.code == 2 and "no such page: moment_arm" in capsys.readouterr().err


def test_the_shared_opening_makes_the_folder(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(SCRIPTS))
    sys.modules.pop("validation_page", None)
    from validation_page import page_arguments

    args = page_arguments(
        "Generate a page.\n\nmore",
        ["--out", str(tmp_path / "a" / "b"), "--step", "3"],
        lambda p: p.add_argument("--step", type=float, default=15.0),
    )
    assert args.out == tmp_path / "a" / "b" and args.out.is_dir() and args.step == 3.0


def test_the_arm_swing_check_adds_nothing_for_arms_fixed_in_the_trunk():
    """docs/validation/grf_prediction.md's arm swing check (scripts/validate_grf_prediction.py, arm_swing_wrench):
    arm markers moved with the head-arms-trunk as one rigid body add no force or moment to the motion's wrench (the
    rigid model's arms are those arms), while subject01's measured ones do, by no more than its arms' weight."""
    import dataclasses

    import numpy as np
    import pinocchio as pin

    from tlem.io.trial import Markers
    from tlem.pipeline.motion import prepare_motion

    spec = importlib.util.spec_from_file_location("validate_grf_prediction", SCRIPTS / "validate_grf_prediction.py")
    page = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(page)
    s01 = Path(__file__).resolve().parents[1] / "tlem" / "data" / "examples" / "opensim-subject01"
    motion = prepare_motion(
        trial_path=s01 / "subject01_walk1.trc", static=s01 / "subject01_static.trc", mass=72.6, height=1.80,
        ground="plates",
    )  # fmt: skip
    force, moment = page.arm_swing_wrench(motion)
    assert 1.0 < np.sqrt(np.mean(force**2)) < 0.1 * 72.6 * 9.81 and np.isfinite(moment).all()
    pm, markers = motion.model.pin_model, motion.trial.markers
    data, positions = pm.createData(), markers.positions.copy()
    names = list(markers.names)
    arm = [names.index(n) for side in page.ARM_MARKERS.values() for n in side]
    pin.forwardKinematics(pm, data, motion.dynamics.q[0])
    first = data.oMi[pm.getJointId(page.HAT_JOINT)].copy()
    local = [first.actInv(positions[0, j]) for j in arm]
    for k, q in enumerate(motion.dynamics.q):
        pin.forwardKinematics(pm, data, q)
        hat = data.oMi[pm.getJointId(page.HAT_JOINT)]
        positions[k, arm] = [hat.act(x) for x in local]
    rigid_trial = dataclasses.replace(motion.trial, markers=Markers(markers.names, markers.time, positions))
    force, moment = page.arm_swing_wrench(dataclasses.replace(motion, trial=rigid_trial))
    np.testing.assert_allclose(force, 0.0, atol=1e-6)
    np.testing.assert_allclose(moment, 0.0, atol=1e-6)
