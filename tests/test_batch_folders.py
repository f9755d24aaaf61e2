"""A batch folder and the other commands' result folders never take each other's place (docs/output_safety.md).

`tlem run --out` (or scale, strength, ...) on a `tlem batch` folder deleted the whole folder, a user's files in
it too, without --force (its marker lists no files: a batch fills its folder in, never writes it whole); and
`tlem batch --out` on another command's result wrote its trials into it. Both are refused now before anything
runs, one line naming the folder; --force replaces the folder (everything in it deleted). The batch folders here
are made as a batch makes them (make_batch_folder, its trials' folders written atomically) without running a
trial; the one batch that runs is in-process, on a trial that fails at once.
"""

from __future__ import annotations

import json
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import pytest
from helpers.no_computation import forbid_computation

import tlem
import tlem.analyses.strength
import tlem.io.read
import tlem.pipeline.batch
import tlem.pipeline.cluster
import tlem.pipeline.gait
import tlem.stages.calibration
from tlem.cli import main
from tlem.errors import TlemError
from tlem.output import folders
from tlem.output.batch import make_batch_folder

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
WALK, STATIC = EXAMPLE / "subject01_walk1.trc", EXAMPLE / "subject01_static.trc"
STRENGTH = ["strength", "--coordinate", "knee_angle_r", "--step", "30"]


@pytest.fixture
def no_computation(monkeypatch):
    """Every expensive entry point of the folder-writing commands, and a batch's cluster, fail the test if called."""
    forbid_computation(monkeypatch, (tlem.pipeline.batch, "session_client"))
    monkeypatch.setattr(tlem.pipeline.cluster, "start_worker_server", lambda: None)  # no fork server for a refusal


def snapshot(folder: Path) -> dict[str, bytes | None]:
    """Every file (its bytes) and folder (None) under ``folder``."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() if p.is_file() else None for p in folder.rglob("*")}


def batch_folder(out: Path) -> dict[str, bytes | None]:
    """A batch folder as `tlem batch` leaves it (a trial's result, the report, cohort/), with a user's notes
    beside them; its snapshot."""
    make_batch_folder(out)
    for name, file in (("walk0", "summary.json"), ("cohort", "cycles.csv")):
        with folders.atomic_folder(out / name) as tmp:
            (tmp / file).write_text("{}\n")
    (out / "batch_report.csv").write_text("trial,subject,status\nwalk0,subject01,done\n")
    (out / "notes.txt").write_text("subject01 limped on the second day\n")
    return snapshot(out)


def one_line_error(capsys, *words: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


def commands(tmp_path: Path, out: Path) -> dict[str, list[str]]:
    model = tmp_path / "model"
    model.mkdir(exist_ok=True)
    return {
        "run": ["run", str(WALK), "--static", str(STATIC), "--mass", "72.6", "--plots", "none", "--out", str(out)],
        "demo": ["demo", "--out", str(out)],
        "scale": ["scale", str(STATIC), "--mass", "72.6", "--out", str(out)],
        "ik": ["ik", str(WALK), "--model", str(model), "--out", str(out)],
        "scenario": ["scenario", "run", "weak_hip_abductors", "--trial", str(WALK), "--out", str(out)],
        "strength": [*STRENGTH, "--out", str(out)],
    }


@pytest.mark.parametrize("command", ["run", "demo", "scale", "ik", "scenario", "strength"])
def test_another_command_refuses_a_batch_folder_before_computing(tmp_path, capsys, no_computation, command):
    out = tmp_path / "bnotes"
    before = batch_folder(out)
    assert main(commands(tmp_path, out)[command]) == 2
    one_line_error(capsys, "bnotes", "`tlem batch` folder", "nothing was written", "--force")
    assert snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bnotes", "model"]  # no temporary, no lock left


def test_force_replaces_a_batch_folder(tmp_path, capsys):
    out = tmp_path / "bnotes"
    batch_folder(out)
    assert main([*STRENGTH, "--out", str(out), "--force"]) == 0
    assert f"replacing the batch folder {out} and everything in it" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [folders.MARKER, "strength_knee_angle_r.csv", "strength.png", "strength.json"]
    )
    assert not folders.is_batch_folder(out)


def test_a_batch_folder_is_not_replaced_through_the_api(tmp_path):
    out = tmp_path / "bnotes"
    before = batch_folder(out)
    with pytest.raises(TlemError, match="`tlem batch` folder"), folders.atomic_folder(out) as tmp:
        (tmp / "summary.json").write_text("{}\n")
    assert snapshot(out) == before and sorted(p.name for p in tmp_path.iterdir()) == ["bnotes"]


def session(tmp_path: Path) -> Path:
    """A session of one trial that fails at once (not a marker file)."""
    bad = tmp_path / "broken_walk.trc"
    bad.write_text("PathFileType\t4\t(X/Y/Z)\tbroken.trc\nthis is not a marker file\n")
    path = tmp_path / "session.toml"
    path.write_text(f'[[trial]]\nname = "broken"\ntrial = "{bad}"\n')
    return path


def strength_result(out: Path) -> dict[str, bytes | None]:
    assert main([*STRENGTH, "--out", str(out)]) == 0
    return snapshot(out)


def test_batch_refuses_another_commands_result_before_any_cluster(tmp_path, capsys, monkeypatch):
    out = tmp_path / "st"
    before = strength_result(out)
    made = tmp_path / "made"  # a result written through the API (write_results and the like)
    with folders.atomic_folder(made) as tmp:
        (tmp / "summary.json").write_text("{}\n")
    made_before = snapshot(made)
    capsys.readouterr()

    def cluster_started(*args, **kwargs):
        raise AssertionError("the batch started a cluster over a folder it must refuse")

    monkeypatch.setattr(tlem.pipeline.batch, "session_client", cluster_started)
    monkeypatch.setattr(tlem.pipeline.cluster, "start_worker_server", lambda: None)
    for folder, words in ((out, ("st", "`tlem strength")), (made, ("made",))):
        assert main(["batch", str(session(tmp_path)), "--out", str(folder)]) == 2
        one_line_error(capsys, *words, "not a batch folder", "mix", "nothing was written", "--force")
    assert snapshot(out) == before and snapshot(made) == made_before
    assert not folders.is_batch_folder(out)


def test_batch_force_replaces_another_commands_result(tmp_path, monkeypatch):
    from distributed import Client, LocalCluster

    @contextmanager
    def in_process(client, workers, scheduler):
        with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
            with Client(cluster) as here:
                yield here

    monkeypatch.setattr(tlem.pipeline.batch, "session_client", in_process)
    monkeypatch.setattr(tlem.pipeline.cluster, "start_worker_server", lambda: None)
    out = tmp_path / "st"
    strength_result(out)
    assert main(["batch", str(session(tmp_path)), "--out", str(out), "--force"]) == 1  # its one trial failed
    assert folders.is_batch_folder(out)
    assert sorted(p.name for p in out.iterdir()) == [folders.MARKER, "batch_report.csv", "cohort"]  # no strength file
    assert json.loads((out / folders.MARKER).read_text())["command"] == "batch"
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no old folder, no lock left
