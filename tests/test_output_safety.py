"""Output folders never cost a user's files: refused before computing, inputs never deleted, interrupted
runs leave nothing behind, files follow the umask, negative time windows parse (issue 16).

The refusals are checked in-process with every expensive step replaced by a function that fails the
test if it is called (so "before the computation" is checked, not timed); the signals in a subprocess
running ``python -m tlem.cli``, each under a timeout.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import pytest
from helpers.no_computation import forbid_computation

from tlem.cli import build_parser, join_negative_values, main
from tlem.io.files import write_text_atomic
from tlem.output import folders

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
WALK, STATIC = EXAMPLE / "subject01_walk1.trc", EXAMPLE / "subject01_static.trc"
TIMEOUT_S = 120


@pytest.fixture
def no_computation(monkeypatch):
    """Every expensive entry point of the folder-writing commands fails the test when called."""
    forbid_computation(monkeypatch)


def user_folder(path: Path) -> dict[str, bytes]:
    """A folder of someone's documents (not a tlem result); returns its files' contents."""
    path.mkdir(parents=True, exist_ok=True)
    files = {"thesis.docx": b"chapter 1", "notes/todo.txt": b"buy milk"}
    for name, data in files.items():
        (path / name).parent.mkdir(parents=True, exist_ok=True)
        (path / name).write_bytes(data)
    return files


def intact(path: Path, files: dict[str, bytes]) -> bool:
    return all((path / name).read_bytes() == data for name, data in files.items())


def commands(tmp_path: Path, out: Path) -> dict[str, list[str]]:
    model = tmp_path / "model"
    model.mkdir(exist_ok=True)
    return {
        "run": ["run", str(WALK), "--static", str(STATIC), "--mass", "72.6", "--out", str(out)],
        "demo": ["demo", "--out", str(out)],
        "scale": ["scale", str(STATIC), "--mass", "72.6", "--out", str(out)],
        "ik": ["ik", str(WALK), "--model", str(model), "--out", str(out)],
        "scenario": ["scenario", "run", "weak_hip_abductors", "--trial", str(WALK), "--out", str(out)],
        "strength": ["strength", "--coordinate", "knee_angle_r", "--out", str(out)],
    }


def one_line_error(capsys, *names: str) -> str:
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for name in names:
        assert name in err, err
    return err


@pytest.mark.parametrize("command", ["run", "demo", "scale", "ik", "scenario", "strength"])
def test_a_folder_that_is_not_a_tlem_result_is_refused_before_computing(tmp_path, capsys, no_computation, command):
    out = tmp_path / "documents"
    files = user_folder(out)
    assert main(commands(tmp_path, out)[command]) == 2
    one_line_error(capsys, "documents", "not a tlem result", "--force")
    assert intact(out, files) and sorted(p.name for p in tmp_path.iterdir()) == ["documents", "model"]


def test_an_input_inside_out_is_refused_even_with_force(tmp_path, capsys, no_computation):
    study = tmp_path / "study"
    study.mkdir()
    for source in EXAMPLE.glob("subject01_*"):
        shutil.copy(source, study / source.name)
    before = {p.name: p.read_bytes() for p in study.iterdir()}
    argv = ["run", str(study / WALK.name), "--static", str(study / STATIC.name), "--mass", "72.6", "--out", str(study)]
    assert main([*argv, "--force"]) == 2
    one_line_error(capsys, "subject01_walk1.trc", "input", "inside the output folder")
    # the same for an input folder (ik's model)
    model = study / "model"
    model.mkdir()
    assert main(["ik", str(WALK), "--model", str(model), "--out", str(study), "--force"]) == 2
    one_line_error(capsys, "model", "inside the output folder")
    assert {p.name: p.read_bytes() for p in study.iterdir() if p.is_file()} == before


def test_force_replaces_a_folder_that_is_no_tlem_result(tmp_path):
    out = tmp_path / "documents"
    user_folder(out)
    assert main(["strength", "--coordinate", "knee_angle_r", "--step", "30", "--out", str(out), "--force"]) == 0
    assert folders.is_tlem_result(out) and not (out / "thesis.docx").exists()
    assert (out / "strength_knee_angle_r.csv").is_file()


def test_a_previous_result_is_replaced_and_nothing_beside_it(tmp_path):
    out = tmp_path / "strength"
    argv = ["strength", "--coordinate", "knee_angle_r", "--step", "30", "--out", str(out)]
    assert main(argv) == 0
    marker = json.loads((out / folders.MARKER).read_text())
    assert marker["command"].startswith("tlem strength") and marker["tlem_version"]
    (tmp_path / "beside.txt").write_text("mine\n")
    assert main([*argv[:-2], "--coordinate", "hip_flexion_r", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [folders.MARKER, "strength_hip_flexion_r.csv", "strength.png", "strength.json"]
    )
    assert (tmp_path / "beside.txt").read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["beside.txt", "strength"]  # no temporaries left


def test_an_empty_folder_is_used(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert main(["strength", "--coordinate", "knee_angle_r", "--step", "30", "--out", str(out)]) == 0
    assert folders.is_tlem_result(out)


def cannot_make_in(folder: Path) -> bool:
    probe = folder / ".tlem-probe-test"
    try:
        probe.mkdir()
    except OSError:
        return True
    probe.rmdir()
    return False


def read_only_folder(tmp_path: Path) -> Path:
    """A folder this process cannot write in: a 0555 folder, or (as root, who ignores modes) /sys."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    folder.chmod(0o555)
    if cannot_make_in(folder):
        return folder
    folder.chmod(0o755)
    if Path("/sys").is_dir() and cannot_make_in(Path("/sys")):
        return Path("/sys")
    pytest.skip("no folder this process cannot write in")


def test_a_read_only_parent_is_refused_before_computing(tmp_path, capsys, no_computation):
    parent = read_only_folder(tmp_path)
    for command in ("run", "strength"):
        assert main(commands(tmp_path, parent / "results")[command]) == 2
        one_line_error(capsys, str(parent), "cannot write")
    assert not (parent / "results").exists()
    if parent != Path("/sys"):
        parent.chmod(0o755)


@pytest.mark.parametrize("out", [".", "..", "./"])
def test_out_dot_is_one_line_not_a_traceback(tmp_path, capsys, monkeypatch, no_computation, out):
    here = tmp_path / "work" / "here"
    files = user_folder(here)
    monkeypatch.chdir(here)
    assert main(["strength", "--out", out]) == 2
    one_line_error(capsys, "current folder")
    assert intact(here, files)


def test_files_follow_the_umask(tmp_path):
    previous = os.umask(0o027)
    try:
        assert main(["strength", "--coordinate", "knee_angle_r", "--step", "30", "--out", str(tmp_path / "r")]) == 0
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "r").stat().st_mode) == 0o750
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in (tmp_path / "r").iterdir()}
    assert set(modes.values()) == {0o640}, modes  # mkdtemp/mkstemp alone would give 0700 and 0600


def test_single_files_follow_the_umask(tmp_path):
    """The one-file writer (.sto/.mot, URDF, moment-arm CSV) too: mkstemp's 0600 is not left on the file."""
    previous = os.umask(0o027)
    try:
        path = write_text_atomic(tmp_path / "a.csv", "# tlem\n")
    finally:
        os.umask(previous)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


def test_negative_time_windows_parse():
    assert join_negative_values(["run", "t.trc", "--time", "-5:-1", "--out", "o"]) == [
        "run",
        "t.trc",
        "--time=-5:-1",
        "--out",
        "o",
    ]
    assert join_negative_values(["moment-arms", "--range", "-10:120:5"]) == ["moment-arms", "--range=-10:120:5"]
    assert join_negative_values(["run", "--time", "-5", "--out", "-x"]) == ["run", "--time", "-5", "--out", "-x"]
    args = build_parser().parse_args(join_negative_values(["run", "t.trc", "--time", "-5:-1", "--out", "o"]))
    assert args.time == "-5:-1"
    args = build_parser().parse_args(
        join_negative_values(
            ["moment-arms", "--muscle", "m", "--coordinate", "c", "--range", "-10:30:5", "--out", "x.csv"]
        )
    )
    assert args.range == "-10:30:5"


# ---------------------------------------------------------------------------------------------
# Interrupted runs (a real `tlem run` on 0.2 s of subject01, in a subprocess)
RUN = [
    sys.executable,
    "-m",
    "tlem.cli",
    "run",
    str(WALK),
    "--static",
    str(STATIC),
    "--mass",
    "72.6",
    "--height",
    "1.80",
    "--time",
    "0.6:0.8",
]


def start_run(out: Path) -> subprocess.Popen:
    return subprocess.Popen([*RUN, "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def temporaries(out: Path) -> list[Path]:
    return [p for p in out.parent.iterdir() if p.name.startswith(f".{out.name}.")]


def wait_for_temporary(process: subprocess.Popen, out: Path) -> Path:
    """The run's temporary folder, once it holds its marker (the run is writing its results)."""
    deadline = time.monotonic() + TIMEOUT_S
    while time.monotonic() < deadline:
        found = [p for p in temporaries(out) if (p / folders.MARKER).exists()]
        if found:
            return found[0]
        if process.poll() is not None:
            pytest.fail(f"the run ended (status {process.returncode}) before writing: {process.stderr.read()}")
        time.sleep(0.005)
    process.kill()
    pytest.fail("the run did not start writing in time")


def test_sigterm_while_writing_leaves_nothing(tmp_path):
    out = tmp_path / "results"
    process = start_run(out)
    wait_for_temporary(process, out)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=TIMEOUT_S)
    assert process.returncode == 128 + signal.SIGTERM, err
    assert err.strip() == "tlem run: stopped by SIGTERM"
    assert list(tmp_path.iterdir()) == []  # neither the temporary nor a half-written folder


def test_the_next_run_removes_what_a_killed_run_left(tmp_path):
    out = tmp_path / "results"
    process = start_run(out)
    wait_for_temporary(process, out)
    process.kill()  # SIGKILL: nothing can clean up
    process.communicate(timeout=TIMEOUT_S)
    left = temporaries(out)
    assert left, "the killed run should have left its temporary folder"
    foreign = tmp_path / f".{out.name}.abcdefgh"  # the same name pattern, but no marker of tlem's: not touched
    foreign.mkdir()
    (foreign / "keep.txt").write_text("not tlem's\n")
    process = start_run(out)
    _, err = process.communicate(timeout=TIMEOUT_S)
    assert process.returncode == 0, err
    assert folders.is_tlem_result(out)
    assert temporaries(out) == [foreign] and (foreign / "keep.txt").exists()


def test_a_temporary_of_a_running_process_is_left_alone(tmp_path):
    out = tmp_path / "results"
    busy = tmp_path / f".{out.name}.k2j4h5g6"
    busy.mkdir()
    (busy / folders.MARKER).write_text(json.dumps({"pid": os.getpid(), "host": os.uname().nodename}))
    dead = tmp_path / f".{out.name}.old-999999999"
    dead.mkdir()
    (dead / folders.MARKER).write_text(json.dumps({"pid": 999999999, "host": os.uname().nodename}))
    probe = tmp_path / f".{out.name}.probe-abcd1234"  # prepare_output's write test, killed before removing it
    probe.mkdir()
    other = tmp_path / ".other.abcd1234"  # another destination's temporary
    other.mkdir()
    (other / folders.MARKER).write_text(json.dumps({"pid": 999999999, "host": os.uname().nodename}))
    assert sorted(folders.remove_leftovers(out)) == sorted([dead, probe])
    assert busy.exists() and other.exists() and not dead.exists() and not probe.exists()


# ---------------------------------------------------------------------------------------------
# Single files (moment-arms, render, view --html): a file tlem did not write is not replaced without --force
def test_a_file_tlem_did_not_write_is_refused_before_computing(tmp_path, capsys, no_computation):
    mine = {name: tmp_path / name for name in ("mine.csv", "mine.png", "mine.html")}
    for path in mine.values():
        path.write_bytes(b"\x89PNG\r\n\x1a\n my holiday" if path.suffix == ".png" else b"my own work\n")
    before = {p: p.read_bytes() for p in mine.values()}
    for argv in (
        [
            "moment-arms",
            "--muscle",
            "gluteus_medius_r",
            "--coordinate",
            "hip_flexion_r",
            "--range",
            "0:30:10",
            "--out",
            str(mine["mine.csv"]),
        ],
        [
            "moment-arms",
            "--muscle",
            "gluteus_medius_r",
            "--coordinate",
            "hip_flexion_r",
            "--range",
            "0:30:10",
            "--out",
            str(tmp_path / "new.csv"),
            "--plot",
            str(mine["mine.png"]),
        ],
        ["render", "--out", str(mine["mine.png"])],
        ["view", "--html", str(mine["mine.html"])],
    ):
        assert main(argv) == 2
        one_line_error(capsys, "mine.", "not written by tlem", "--force")
    assert {p: p.read_bytes() for p in mine.values()} == before and not (tmp_path / "new.csv").exists()


def test_files_tlem_wrote_are_replaced(tmp_path):
    csv, png = tmp_path / "ma.csv", tmp_path / "ma.png"
    argv = [
        "moment-arms",
        "--muscle",
        "gluteus_medius_r",
        "--coordinate",
        "hip_flexion_r",
        "--range",
        "0:30:15",
        "--out",
        str(csv),
        "--plot",
        str(png),
    ]
    assert main(argv) == 0 and folders.is_tlem_file(csv) and folders.is_tlem_file(png)
    first = csv.read_text()
    assert main([*argv[:6], "-10:30:20", *argv[7:]]) == 0  # the same files, other angles: replaced
    assert folders.is_tlem_file(png)

    def rows(text):
        return {
            float(ln.split(",")[0]): ln.split(",")[1:]
            for ln in text.splitlines()[1:]
            if not ln.startswith("#") and not ln.startswith("hip")
        }

    old, new = rows(first), rows(csv.read_text())
    assert sorted(old) == [0.0, 15.0, 30.0] and sorted(new) == [-10.0, 10.0, 30.0]  # the new angles only
    assert new[30.0] == old[30.0]  # the same model at the same angle: the same moment arms


# ---------------------------------------------------------------------------------------------
# The bad-input corpus, rerun (issue 28): a user's file in a previous result, a full disk, two runs at once,
# an interrupted run's temporary, --force over a symlink
STRENGTH = ["strength", "--coordinate", "knee_angle_r", "--step", "30"]


def test_a_file_put_into_a_previous_result_is_not_deleted(tmp_path, capsys):
    """The "replaced whole" rule deleted a file a user had put into an earlier result folder; the marker now
    lists what the run wrote, and a result holding anything else is refused (named) before computing."""
    out = tmp_path / "results"
    assert main([*STRENGTH, "--out", str(out)]) == 0
    written = json.loads((out / folders.MARKER).read_text())["files"]
    assert sorted(written) == sorted(p.name for p in out.iterdir() if p.name != folders.MARKER)
    capsys.readouterr()
    (out / "notes_for_surgeon.txt").write_text("left knee worse since June\n")
    (out / "extra").mkdir()
    (out / "extra" / "photo.jpg").write_bytes(b"\xff\xd8")
    assert main([*STRENGTH, "--out", str(out)]) == 2
    one_line_error(capsys, "results", "notes_for_surgeon.txt", "extra/", "did not write", "--force")
    assert (out / "notes_for_surgeon.txt").read_text() == "left knee worse since June\n"
    assert (out / "extra" / "photo.jpg").exists()
    # without the user's files the previous result is replaced, and the run says so first (a file browser's
    # .DS_Store is no one's work)
    (out / "notes_for_surgeon.txt").unlink()
    shutil.rmtree(out / "extra")
    (out / ".DS_Store").write_bytes(b"\x00\x00\x00\x01Bud1")
    assert main([*STRENGTH, "--out", str(out)]) == 0
    assert f"replacing the previous result in {out} (written by `tlem strength" in capsys.readouterr().out


def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, capsys, monkeypatch):
    """ENOSPC while the plots are written (the corpus's 53-line traceback from gait_plots): one line naming the
    folder and the cause, exit 2, no temporary left, the previous result kept."""
    import errno

    import matplotlib.figure

    out = tmp_path / "results"
    assert main([*STRENGTH, "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def full(self, fname, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(fname))

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", full)
    assert main([*STRENGTH, "--out", str(out)]) == 2
    one_line_error(capsys, str(out), "No space left on device", "nothing was written")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no temporary left
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_a_full_file_system_is_one_line(tmp_path, capsys):
    """The same on a real full file system: a 32 kB tmpfs, smaller than the strength plot (root only; skipped
    elsewhere)."""
    mount = tmp_path / "small"
    mount.mkdir()
    if (
        os.geteuid() != 0
        or subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=32k", "tmpfs", str(mount)], capture_output=True
        ).returncode
        != 0
    ):
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        assert main([*STRENGTH, "--out", str(mount / "results")]) == 2
        one_line_error(capsys, "results", "No space left on device")
        assert list(mount.iterdir()) == []
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def test_a_run_writing_the_same_folder_now_is_refused(tmp_path, capsys):
    """A second run to an --out another live run is writing (its temporary beside it) stops at once."""
    out = tmp_path / "results"
    other = subprocess.Popen(["sleep", "60"])  # stands for the other tlem process
    try:
        busy = tmp_path / f".{out.name}.k2j4h5g6"
        busy.mkdir()
        (busy / folders.MARKER).write_text(
            json.dumps({"pid": other.pid, "host": os.uname().nodename, "command": "tlem run walk.c3d --out results"})
        )
        assert main([*STRENGTH, "--out", str(out)]) == 2
        one_line_error(capsys, "results", "another tlem run is writing this folder now", f"pid {other.pid}")
        assert busy.exists() and not out.exists()
    finally:
        other.kill()
        other.wait()


def test_a_run_holding_the_lock_stops_a_second_at_once(tmp_path, capsys):
    """The lock ``.OUT.lock`` (taken before the computation): another live process's stops this run before it
    computes; a dead process's is replaced, and no lock is left when the command ends."""
    out = tmp_path / "results"
    lock = tmp_path / ".results.lock"
    other = subprocess.Popen(["sleep", "60"])
    try:
        lock.write_text(json.dumps({"pid": other.pid, "host": os.uname().nodename, "command": "tlem run a.c3d"}))
        assert main([*STRENGTH, "--out", str(out)]) == 2
        one_line_error(
            capsys, "results", "another tlem run is writing this folder now", "`tlem run a.c3d`", f"pid {other.pid}"
        )
        assert lock.exists() and not out.exists()
    finally:
        other.kill()
        other.wait()
    assert main([*STRENGTH, "--out", str(out)]) == 0  # the process is gone: its lock is replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_two_runs_started_together_one_refuses(tmp_path):
    """Two real `tlem run` processes to one --out: the second, started while the first computes, stops at once
    (before, it computed and then replaced the first's result without a word)."""
    out = tmp_path / "results"
    first = start_run(out)
    deadline = time.monotonic() + TIMEOUT_S
    while not (tmp_path / ".results.lock").exists():
        assert first.poll() is None and time.monotonic() < deadline, first.stderr.read()
        time.sleep(0.01)
    second = start_run(out)
    _, err = second.communicate(timeout=TIMEOUT_S)
    assert second.returncode == 2 and "another tlem run is writing this folder now" in err, err
    assert len(err.strip().splitlines()) == 1 and f"pid {first.pid}" in err, err
    _, err = first.communicate(timeout=TIMEOUT_S)
    assert first.returncode == 0, err
    assert folders.is_tlem_result(out) and sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_a_full_disk_writing_a_single_file_is_one_line(tmp_path, capsys, monkeypatch):
    import errno

    import tlem.io.files

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(tlem.io.files.os, "fsync", full)
    csv = tmp_path / "ma.csv"
    assert (
        main(
            [
                "moment-arms",
                "--muscle",
                "gluteus_medius_r",
                "--coordinate",
                "hip_flexion_r",
                "--range",
                "0:30:15",
                "--out",
                str(csv),
            ]
        )
        == 2
    )
    one_line_error(capsys, str(csv), "No space left on device")
    assert list(tmp_path.iterdir()) == []


def test_a_result_written_meanwhile_by_another_run_is_not_replaced(tmp_path):
    """Two runs to the same --out at once: the one finishing second does not replace the first's result."""
    out = tmp_path / "results"
    folders.prepare_output(out)  # this run checks the folder (absent), then computes ...
    out.mkdir()  # ... while another run finishes its result there
    (out / folders.MARKER).write_text(json.dumps({"pid": 999999999, "command": "tlem run other.c3d"}))
    (out / "summary.json").write_text("{}\n")
    with pytest.raises(folders.TlemError, match="written by another run while this one ran.*tlem run other.c3d"):
        with folders.atomic_folder(out) as tmp:
            (tmp / "summary.json").write_text('{"mine": 1}\n')
    assert (out / "summary.json").read_text() == "{}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


def test_view_of_an_interrupted_runs_temporary_says_so(tmp_path, capsys):
    """`tlem view .results.xxxxxxxx` (a SIGKILLed run's folder) says it is an interrupted run, not "no results"."""
    left = tmp_path / ".results.ab12cd34"
    left.mkdir()
    (left / folders.MARKER).write_text(
        json.dumps({"pid": 999999999, "host": os.uname().nodename, "command": "tlem run walk.c3d --out results"})
    )
    (left / "summary.json").write_text("{}\n")
    assert main(["view", str(left), "--html", str(tmp_path / "page.html")]) == 2
    one_line_error(capsys, str(left), "interrupted run", "rerun")
    assert not (tmp_path / "page.html").exists()


def test_force_over_a_symlinked_out_leaves_no_link_behind(tmp_path):
    real = tmp_path / "real"
    files = user_folder(real)
    link = tmp_path / "link_out"
    link.symlink_to(real, target_is_directory=True)
    assert main([*STRENGTH, "--out", str(link), "--force"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link_out", "real"]  # no .link_out.old-* left
    assert not link.is_symlink() and folders.is_tlem_result(link) and intact(real, files)
