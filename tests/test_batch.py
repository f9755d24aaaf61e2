"""The batch (tlem.pipeline.batch, tlem.output.batch, tlem.output.cycles, tlem.output.cohort).

The session file, the cycle-normalised table against curves known in closed form, and the batch on
real processes: a LocalCluster of two workers with one worker killed mid-batch, and a ``dask
scheduler`` and ``dask worker`` started as separate processes on 127.0.0.1 (``tlem batch --scheduler``).
The trials are short windows of the bundled subject01 walk (0.2 s each) so that the tests stay short.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from helpers.timeouts import time_limit

from tlem.errors import TlemError
from tlem.output.plotting import DEFAULT_BATCH_PLOTS
from tlem.pipeline.batch import input_hash, read_session
from tlem.pipeline.gait import GaitResults

EXAMPLES = Path(__file__).resolve().parents[1] / "tlem" / "data" / "examples"
SUBJECT01 = EXAMPLES / "opensim-subject01"
BIN = Path(sys.executable).parent


def _session(tmp_path: Path, windows, *, broken: bool = False, name="session.toml") -> Path:
    lines = [
        "[defaults]",
        f'static = "{SUBJECT01 / "subject01_static.trc"}"',
        "mass = 72.6",
        "height = 1.80",
        'subject = "subject01"',
        "",
    ]
    for k, window in enumerate(windows):
        lines += [
            "[[trial]]",
            f'name = "walk{k}"',
            f'trial = "{SUBJECT01 / "subject01_walk1.trc"}"',
            f'time = "{window}"',
            "",
        ]
    if broken:
        bad = tmp_path / "broken_walk.trc"
        bad.write_text("PathFileType\t4\t(X/Y/Z)\tbroken.trc\nthis is not a marker file\n")
        lines += ["[[trial]]", 'name = "broken"', f'trial = "{bad}"', ""]
    path = tmp_path / name
    path.write_text("\n".join(lines))
    return path


# ---------------------------------------------------------------- the session file


def test_session_toml_and_csv_give_the_same_trials(tmp_path):
    (tmp_path / "data").mkdir()
    toml = tmp_path / "s.toml"
    toml.write_text(
        '[defaults]\nmass = 70\n[[trial]]\ntrial = "data/a.trc"\nstatic = "data/st.trc"\ntime = "0.5:1.5"\n'
        'sigma = 60\nweight = "R.Heel=2 L.Toe=0"\n[[trial]]\ntrial = "data/b.trc"\nstatic = "data/st.trc"\n'
    )
    csv = tmp_path / "s.csv"
    csv.write_text(
        "trial,static,mass,time,sigma,weight\ndata/a.trc,data/st.trc,70,0.5:1.5,60,R.Heel=2 L.Toe=0\n"
        "data/b.trc,data/st.trc,70,,,\n"
    )
    a, b = read_session(toml), read_session(csv)
    assert a == b
    assert [s.name for s in a] == ["a", "b"] and {s.subject for s in a} == {"st"}  # the static names the subject
    assert a[0].trial == (tmp_path / "data" / "a.trc").resolve() and a[0].time_range == (0.5, 1.5)
    assert a[0].settings.sigma_n_cm2 == 60.0 and a[0].settings.ik_marker_weights == {"R.Heel": 2.0, "L.Toe": 0.0}
    assert a[1].time_range is None and a[1].settings.sigma_n_cm2 == 45.0
    assert input_hash(a[0]) != input_hash(a[1])


@pytest.mark.parametrize(
    "text, message",
    [
        ('[[trial]]\ntrial = "a.trc"\nspeed = 3\n', "unknown key(s) speed"),
        ('[[trial]]\nstatic = "a.trc"\n', "no 'trial'"),
        ('[[trial]]\ntrial = "a.trc"\ntime = "2:1"\n', "STOP must be after START"),
        ('[[trial]]\ntrial = "a.trc"\nmass = "heavy"\n', "mass must be a number"),
        ('[[trial]]\ntrial = "a.trc"\nsigma = 1000\n', "sigma_n_cm2"),
        ('[[trial]]\ntrial = "x/a.trc"\n[[trial]]\ntrial = "y/a.trc"\n', "distinct 'name'"),
        (
            '[[trial]]\ntrial = "a.trc"\nsubject = "s"\nmass = 70\n[[trial]]\ntrial = "b.trc"\nsubject = "s"\nmass = 80\n',
            "one subject has one scaled model",
        ),
        ("[[trial]\n", "not a valid TOML"),
        ("", "lists no trial"),
    ],
)
def test_session_errors_are_one_line_naming_the_file(tmp_path, text, message):
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.raises(TlemError) as error:
        read_session(path)
    assert message in str(error.value) and error.value.path == path and "\n" not in str(error.value)


@pytest.mark.parametrize(
    "name, problem",
    [
        ("../escaped", "is a path"),
        ("/tmp/tlem-absname", "is an absolute path"),
        ("a/b", "is a path"),
        ("a\\b", "is a path"),
        (".", "starts with '.'"),
        ("..", "starts with '.'"),
        ("", "is empty"),
        ("cohort", "is the batch's own cohort folder"),
        ("batch_report.csv", "is the batch's own report"),
    ],
)
def test_a_trial_name_that_is_no_plain_folder_name_is_a_session_error(tmp_path, capsys, monkeypatch, name, problem):
    """A trial's name is its result folder in --out: a path in it wrote outside the batch folder (or nested
    folders), and exited 0; now the session is refused before anything runs, exit 2, naming the file, the trial
    and the name."""
    from tlem.cli import main
    from tlem.pipeline import batch, cluster

    def started(*args, **kwargs):
        raise AssertionError("the batch started a cluster for a session it must refuse")

    monkeypatch.setattr(batch, "session_client", started)
    monkeypatch.setattr(cluster, "start_worker_server", lambda: None)
    monkeypatch.chdir(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    session = work / "session.toml"
    walk = SUBJECT01 / "subject01_walk1.trc"
    session.write_text(  # the name as a TOML literal string: no escapes
        f'[[trial]]\nname = "walk"\ntrial = "{walk}"\n[[trial]]\nname = \'{name}\'\ntrial = "{walk}"\n'
    )
    assert main(["batch", str(session), "--out", str(work / "out"), "--plots", "none"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert f"{session}: trial 2 (subject01_walk1.trc): name {name!r} {problem}" in err, err
    assert sorted(p.name for p in work.iterdir()) == ["session.toml"] and not Path("/tmp/tlem-absname").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]
    # the same through the API, given the trials
    specs = [batch.TrialSpec(name=name, subject="s", trial=walk)]
    with pytest.raises(TlemError, match="trial 1"):
        batch.run_batch(specs, work / "out", progress=False)
    assert not (work / "out").exists()


def test_input_hash_follows_file_contents_and_settings(tmp_path):
    trial = tmp_path / "w.trc"
    trial.write_text("one")
    (tmp_path / "s.toml").write_text(f'[[trial]]\ntrial = "{trial}"\n')
    first = input_hash(read_session(tmp_path / "s.toml")[0])
    assert input_hash(read_session(tmp_path / "s.toml")[0]) == first
    (tmp_path / "w_grf.mot").write_text("forces")  # the ground reactions beside a .trc are an input
    second = input_hash(read_session(tmp_path / "s.toml")[0])
    assert second != first
    (tmp_path / "s.toml").write_text(f'[[trial]]\ntrial = "{trial}"\ncriterion = "forces"\n')
    assert input_hash(read_session(tmp_path / "s.toml")[0]) not in (first, second)
    # --plots: the hash follows it (a rerun asking for other figures runs the trial again); by default the batch's
    spec = read_session(tmp_path / "s.toml")[0]
    assert input_hash(spec) == input_hash(spec, DEFAULT_BATCH_PLOTS) == input_hash(spec, "none")
    assert len({input_hash(spec, "all"), input_hash(spec, "summary"), input_hash(spec, "none")}) == 3


# ---------------------------------------------------------------- the cycle table


def _synthetic_results(mass=70.0):
    """Results whose curves are known functions of the cycle phase: the resampled table must give them."""
    t = np.arange(0.0, 2.5, 0.01)
    cycles = {
        "r": [
            {"start_s": 0.3, "end_s": 1.4, "stance_on_plates": True},
            {"start_s": 1.4, "end_s": 2.6, "stance_on_plates": True},
        ],  # ends after the last frame
        "l": [
            {"start_s": 0.8, "end_s": 1.9, "stance_on_plates": False},  # stance not on the plates
            {"start_s": 1.0, "end_s": 2.2, "stance_on_plates": True},
        ],
    }
    phase = {"r": (t - 0.3) / 1.1, "l": (t - 1.0) / 1.2}  # 0..1 over the kept cycle of each side
    index = pd.Index(t, name="time")
    coords = pd.DataFrame({f"knee_angle_{s}": 30 * np.sin(2 * np.pi * phase[s]) for s in "rl"}, index=index)
    moments = pd.DataFrame({f"knee_angle_{s}_moment": 10 + 5 * phase[s] for s in "rl"}, index=index)
    contact = {}
    for s in "rl":
        contact |= {
            f"hip_{s}_x_N": 300 * phase[s],
            f"hip_{s}_y_N": 400 * phase[s],
            f"hip_{s}_z_N": 0 * t,
            f"hip_{s}_bw": 500 * phase[s] / (mass * 9.81) * 100,
        }
    names = ["a_1_r", "a_2_r", "b_1_r", "a_1_l", "a_2_l", "b_1_l"]
    forces = pd.DataFrame({n: (k + 1) * 10 * phase[n[-1]] for k, n in enumerate(names)}, index=index)
    activations = forces / 100.0
    tags = {"part": ("a", "a", "b", "a", "a", "b"), "side": ("r", "r", "r", "l", "l", "l")}
    pcsa = np.array([1.0, 3.0, 1.0, 1.0, 3.0, 1.0])  # cm² of any unit: only their ratios count
    model = SimpleNamespace(muscles=SimpleNamespace(mmodel=SimpleNamespace(tags=tags, parameters={"pcsa": pcsa})))
    summary = {"inputs": {"mass_kg": mass}, "trial": {"cycles": cycles}}
    return GaitResults(
        coords, moments, forces, activations, None, pd.DataFrame(contact, index=index), None, summary, model=model
    )


def test_cycle_table_resamples_each_complete_cycle_on_the_plates():
    from tlem.output.cycles import cycle_table

    table = cycle_table(_synthetic_results())
    kept = table.groupby(["side", "cycle"])["cycle_start_s"].first()
    assert dict(kept) == {("l", 0): 1.0, ("r", 0): 0.3}  # the second right cycle ends after the frames
    pct = np.linspace(0, 100, 101)

    def curve(side, quantity, variable):
        rows = table[(table.side == side) & (table.quantity == quantity) & (table.variable == variable)]
        assert list(rows.percent) == list(pct)
        return rows.value.to_numpy()

    for s in "rl":
        # linear interpolation of a sampled sine: within (2 pi dt / T)^2 / 8 of its amplitude
        assert np.allclose(curve(s, "angle", "knee_angle"), 30 * np.sin(2 * np.pi * pct / 100), atol=0.02)
        assert np.allclose(curve(s, "moment", "knee_angle"), 10 + 5 * pct / 100)
        assert np.allclose(curve(s, "moment_per_kg", "knee_angle"), (10 + 5 * pct / 100) / 70.0)
        assert np.allclose(curve(s, "contact_force", "hip"), 500 * pct / 100)  # |(300, 400, 0)| = 500
        assert np.allclose(curve(s, "contact_force_bw", "hip"), 500 * pct / 100 / (70 * 9.81) * 100)
    assert np.allclose(curve("r", "muscle_force", "a"), (10 + 20) * pct / 100)  # the part's elements summed
    assert np.allclose(curve("l", "muscle_force", "b"), 60 * pct / 100)
    # their mean weighted by PCSA (1 : 3), as the activation plots weight it
    assert np.allclose(curve("l", "activation", "a"), (1 * 0.4 + 3 * 0.5) / 4 * pct / 100)
    units = table.groupby("quantity")["unit"].first().to_dict()
    assert units == {
        "activation": "1",
        "angle": "deg",
        "contact_force": "N",
        "contact_force_bw": "%BW",
        "moment": "N·m",
        "moment_per_kg": "N·m/kg",
        "muscle_force": "N",
    }


def test_cohort_mean_and_sd_over_cycles(tmp_path):
    from tlem.output.cohort import cohort_table, mean_sd, write_cohort
    from tlem.output.cycles import cycle_table

    paths = []
    for k, mass in enumerate((60.0, 80.0)):
        path = tmp_path / f"t{k}.csv"
        cycle_table(_synthetic_results(mass)).to_csv(path, index=False)
        paths.append((f"t{k}", "s1", path))
    table = cohort_table(paths + [("gone", "s1", tmp_path / "missing.csv")])
    pct, mean, sd, n = mean_sd(table, "moment_per_kg", "knee_angle", "r")
    expected = np.array([(10 + 5 * pct / 100) / m for m in (60.0, 80.0)])
    assert n == 2 and np.allclose(mean, expected.mean(axis=0), rtol=1e-5)
    assert np.allclose(sd, expected.std(axis=0, ddof=1), rtol=1e-4)
    out = write_cohort(paths, tmp_path / "cohort")
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "cycles.csv",
        "inputs.json",
        "session.png",
        "subject_s1.png",
    ]


def test_cohort_table_is_the_trials_tables_behind_their_names(tmp_path):
    """cohort/cycles.csv joins the trials' own cycles.csv text; the same bytes as their tables parsed, joined and
    written again (the values written at FLOAT_FORMAT survive the round trip), names that need quoting quoted, and a
    file of other columns (an older version's) aligned to this version's."""
    from tlem.io.files import csv_text
    from tlem.output.cohort import cohort_table, write_cohort
    from tlem.output.cycles import FLOAT_FORMAT, write_cycle_table

    items = []
    for k, (trial, subject) in enumerate((("t0", "s1"), ('walk, "fast"', "s 2"))):
        folder = tmp_path / f"run{k}"
        write_cycle_table(_synthetic_results(60.0 + 20 * k), folder)
        items.append((trial, subject, folder / "cycles.csv"))
    older = tmp_path / "older.csv"
    pd.read_csv(items[0][2]).drop(columns=["unit"]).to_csv(older, index=False, float_format=FLOAT_FORMAT)
    items.append(("old", "s1", older))
    out = write_cohort(items, tmp_path / "cohort", draw=lambda jobs: None)
    written = (out / "cycles.csv").read_text(encoding="utf-8")
    assert written == csv_text(cohort_table(items), FLOAT_FORMAT)
    table = pd.read_csv(out / "cycles.csv")
    assert set(table["trial"]) == {"t0", 'walk, "fast"', "old"}
    assert table.loc[table["trial"] == "old", "unit"].isna().all()


@pytest.mark.parametrize(
    "change",
    [
        lambda text: text.rstrip("\n"),  # no line end after the last row
        lambda text: text.replace("\n", "\n\n", 3),  # blank lines
        lambda text: text.replace("\n", "\r\n"),  # CRLF
        lambda text: text.replace(",angle,", ',"angle",', 2),  # quoted fields
    ],
    ids=["no final line end", "blank lines", "crlf", "quotes"],
)
def test_a_cycles_file_tlem_did_not_write_so_goes_through_the_table(tmp_path, change):
    from tlem.io.files import csv_text
    from tlem.output.cohort import cohort_table, write_cohort
    from tlem.output.cycles import FLOAT_FORMAT, write_cycle_table

    items = []
    for k in range(2):
        write_cycle_table(_synthetic_results(60.0 + 20 * k), tmp_path / f"run{k}")
        items.append((f"t{k}", "s1", tmp_path / f"run{k}" / "cycles.csv"))
    first = items[0][2]
    first.write_bytes(change(first.read_text(encoding="utf-8")).encode())
    out = write_cohort(items, tmp_path / "cohort", draw=lambda jobs: None)
    assert (out / "cycles.csv").read_text(encoding="utf-8") == csv_text(cohort_table(items), FLOAT_FORMAT)
    assert len(pd.read_csv(out / "cycles.csv")) == 2 * len(pd.read_csv(items[1][2]))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the fork server is Linux's")
def test_the_workers_fork_server_starts_with_the_environment_dask_gives_workers(tmp_path):
    """`tlem batch` starts the server before Dask's nanny could set one BLAS thread a worker: the server (and every
    worker forked from it, whose starting environment /proc shows) must have it from the start."""
    probe = """
import os
os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = "2"
if __name__ == "__main__":
    from tlem.pipeline.cluster import dask_client, start_worker_server
    start_worker_server()
    assert os.environ["OPENBLAS_NUM_THREADS"] == "2"  # this process's own is left as it was
    client, cluster = dask_client(1, None)
    try:
        start = client.run(lambda: open(f"/proc/{os.getpid()}/environ", "rb").read().split(b"\\0"))
    finally:
        client.close()
        cluster.close()
    (environ,) = start.values()
    print(sorted(v.decode() for v in environ if v.split(b"=")[0] in (b"OPENBLAS_NUM_THREADS", b"OMP_NUM_THREADS")))
"""
    script = tmp_path / "probe.py"
    script.write_text(probe)
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip().splitlines()[-1] == "['OMP_NUM_THREADS=1', 'OPENBLAS_NUM_THREADS=1']"


def test_a_cohort_of_the_same_trials_is_kept_and_redrawn_when_they_change(tmp_path):
    from tlem.output.cohort import INPUTS_FILE, write_cohort
    from tlem.output.cycles import write_cycle_table

    items = []
    for k in range(2):
        write_cycle_table(_synthetic_results(60.0 + 20 * k), tmp_path / f"run{k}")
        items.append((f"t{k}", "s1", tmp_path / f"run{k}" / "cycles.csv"))
    drawn = []

    def draw(jobs):  # a stand-in for the plots: a file each
        drawn.append([job[1].name for job in jobs])
        for job in jobs:
            job[1].write_bytes(b"png")

    out = write_cohort(items, tmp_path / "cohort", draw=draw)
    assert drawn == [["subject_s1.png", "session.png"]]
    assert json.loads((out / INPUTS_FILE).read_text())["files"] == ["cycles.csv", "session.png", "subject_s1.png"]
    write_cohort(items, out, draw=draw)
    assert len(drawn) == 1  # the same inputs, every file there: kept
    (out / "session.png").unlink()
    write_cohort(items, out, draw=draw)
    assert len(drawn) == 2  # a file gone: written again
    write_cycle_table(_synthetic_results(90.0), tmp_path / "run1")
    write_cohort(items, out, draw=draw)
    assert len(drawn) == 3  # a trial's table changed: written again
    write_cohort(items[:1], out, draw=draw)
    assert len(drawn) == 4  # another set of trials


def test_cohort_plots_are_drawn_on_the_workers_and_here_where_a_task_fails(tmp_path):
    from distributed import Client, LocalCluster

    from tlem.output.cohort import cohort_curves, cohort_table
    from tlem.output.cycles import write_cycle_table
    from tlem.pipeline.cluster import drawn_on

    write_cycle_table(_synthetic_results(), tmp_path)
    curves = cohort_curves(cohort_table([("t", "s", tmp_path / "cycles.csv")]))
    assert curves[("moment_per_kg", "knee_angle", "r")][3] == 1  # one cycle of that side

    class LosesOneTask:  # a client whose task for lost.png fails (a lost worker) and whose worker draws
        # elsewhere.png on a file system of its own (done, but no file here)
        def submit(self, fn, *args, pure=True):
            def result(timeout=None):
                if args[1].name == "lost.png":
                    raise RuntimeError("worker lost")
                if args[1].name != "elsewhere.png":
                    fn(*args)

            return SimpleNamespace(result=result, cancel=lambda: None)

    names = ("kept.png", "lost.png", "elsewhere.png")
    drawn_on(LosesOneTask())([(curves, tmp_path / name, name) for name in names])
    assert all((tmp_path / name).stat().st_size > 10_000 for name in names)
    with LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster, Client(cluster) as client:
        drawn_on(client)([(curves, tmp_path / "on_a_worker.png", "c")])
    assert (tmp_path / "on_a_worker.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---------------------------------------------------------------- real processes


def _complete(folder: Path, digest: str) -> bool:
    from tlem.output.batch import complete_result

    return complete_result(folder, digest)


def _no_temporaries(out: Path) -> bool:
    return not [p for p in out.iterdir() if p.name.startswith(".") and p.name != ".tlem-result"]


def test_batch_survives_a_killed_worker_and_resumes(tmp_path):
    from distributed import Client, LocalCluster

    from tlem.pipeline.batch import run_batch

    session = _session(tmp_path, ["0.60:0.80", "0.70:0.90"], broken=True)
    out = tmp_path / "batch"
    killed = []

    def kill_a_busy_worker(client):
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            busy = [w for w, keys in client.processing().items() if keys]
            if busy:
                time.sleep(1.0)  # inside its trial (the worker's start-up and the model load take longer)
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.1)

    with (
        time_limit(240),
        LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        Client(cluster) as client,
    ):
        killer = threading.Thread(target=kill_a_busy_worker, args=(client,))
        killer.start()
        report = run_batch(session, out, client=client, progress=False)
        killer.join()
        assert killed, "no worker was killed mid-batch"
        specs = {s.name: s for s in read_session(session)}
        status = dict(zip(report.trial, report.status, strict=False))
        # "skipped": a trial whose worker died after writing its result is not written again when rescheduled
        assert status.pop("broken") == "failed" and set(status.values()) <= {"done", "skipped"} and len(status) == 2
        error = report.set_index("trial").loc["broken", "error"]
        assert "broken_walk.trc" in error and "\n" not in error
        for name in ("walk0", "walk1"):
            assert _complete(out / name, input_hash(specs[name]))
            summary = json.loads((out / name / "summary.json").read_text())
            assert summary["batch"]["name"] == name and summary["trial"]["frames"] >= 10
            row = report.set_index("trial").loc[name]  # the run's warnings reach the report (and the terminal)
            assert row.warnings == len(summary["warnings"]) > 0
            assert row.warning_messages.split(" | ")[0] == " ".join(summary["warnings"][0].split())
        assert not (out / "broken").exists() and _no_temporaries(out)
        written = {n: (out / n / "summary.json").stat().st_mtime_ns for n in ("walk0", "walk1")}
        assert pd.read_csv(out / "batch_report.csv").shape[0] == 3

        again = run_batch(session, out, client=client, progress=False)  # resumed: nothing computed twice
        assert dict(zip(again.trial, again.status, strict=False)) == {
            "walk0": "skipped",
            "walk1": "skipped",
            "broken": "failed",
        }
        assert dict(zip(again.trial, again.warnings, strict=False)) == dict(
            zip(report.trial, report.warnings, strict=False)
        )  # read back
        assert written == {n: (out / n / "summary.json").stat().st_mtime_ns for n in written}


def test_batch_command_on_a_separate_scheduler_and_worker(tmp_path):
    scheduler_file = tmp_path / "scheduler.json"
    session = tmp_path / "session.csv"
    session.write_text(
        "name,trial,static,mass,height,time\n"
        f"w,{SUBJECT01 / 'subject01_walk1.trc'},{SUBJECT01 / 'subject01_static.trc'},72.6,1.80,0.6:0.8\n"
        f"missing,{tmp_path / 'no_such_walk.c3d'},{SUBJECT01 / 'subject01_static.trc'},72.6,1.80,\n"
    )
    env = os.environ | {"DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    processes = []
    try:
        with time_limit(180):
            processes.append(
                subprocess.Popen(
                    [
                        BIN / "dask",
                        "scheduler",
                        "--host",
                        "127.0.0.1",
                        "--port",
                        "0",
                        "--no-dashboard",
                        "--scheduler-file",
                        scheduler_file,
                    ],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
            while not scheduler_file.exists() or not scheduler_file.read_text().strip():
                time.sleep(0.1)
            time.sleep(0.2)  # the file is written whole after it is created
            address = json.loads(scheduler_file.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:")
            processes.append(
                subprocess.Popen(
                    [
                        BIN / "dask",
                        "worker",
                        address,
                        "--nthreads",
                        "1",
                        "--nworkers",
                        "1",
                        "--host",
                        "127.0.0.1",
                        "--no-dashboard",
                    ],
                    env=env,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
            done = subprocess.run(
                [BIN / "tlem", "batch", session, "--out", tmp_path / "out", "--scheduler", address],
                capture_output=True,
                text=True,
                timeout=150,
            )
    finally:
        for p in reversed(processes):
            p.terminate()
        for p in reversed(processes):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    assert done.returncode == 1, done.stderr  # one trial failed: reported, the other written
    assert "Traceback" not in done.stderr + done.stdout
    report = pd.read_csv(tmp_path / "out" / "batch_report.csv", keep_default_na=False)
    assert dict(zip(report.trial, report.status, strict=False)) == {"w": "done", "missing": "failed"}
    assert "no_such_walk.c3d: no such file" in report.set_index("trial").loc["missing", "error"]
    assert "[2/2]" in done.stdout and "1 done, 0 skipped, 1 failed" in done.stdout
    assert done.stdout.startswith(f"2 of 2 trials to run on the Dask scheduler at {address} ...")  # before any trial
    assert _complete(tmp_path / "out" / "w", input_hash(read_session(session)[0]))
    # the batch's default: no per-trial figure, said in its summary
    assert not list((tmp_path / "out" / "w").glob("*.png"))
    assert json.loads((tmp_path / "out" / "w" / "summary.json").read_text())["plots"]["choice"] == "none"
    assert (tmp_path / "out" / "cohort" / "cycles.csv").is_file()  # no complete cycle in 0.2 s: no cohort plot


def test_batch_command_errors_before_any_cluster(tmp_path, capsys):
    from tlem.cli import main

    bad = tmp_path / "s.toml"
    bad.write_text('[[trial]]\ntrial = "a.trc"\nspeed = 3\n')
    for args in (
        [bad, "--out", tmp_path / "o"],
        [tmp_path / "none.toml", "--out", tmp_path / "o"],
        [bad, "--out", tmp_path / "o", "--workers", "0"],
    ):
        assert main(["batch", *map(str, args)]) == 2
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "tlem batch: error:" in err, err
        assert not (tmp_path / "o").exists()


def test_batch_unreachable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch):
    import socket

    from tlem.cli import main
    from tlem.pipeline import cluster

    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 1.0)
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    session = _session(tmp_path, ["0.60:0.80"])
    assert main(["batch", str(session), "--out", str(tmp_path / "o"), "--scheduler", f"tcp://127.0.0.1:{port}"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot reach the Dask scheduler" in err, err
    assert not (tmp_path / "o").exists()


SKIP_PROBE = """
import atexit, json, sys
atexit.register(lambda: open(sys.argv[1], "w").write(json.dumps([m for m in ("dask", "distributed") if m in sys.modules])))
from tlem.cli import main
sys.exit(main(sys.argv[2:]))
"""


def test_a_rerun_that_skips_every_trial_starts_no_cluster(tmp_path):
    """The trials' results written by their task (in this process), then `tlem batch` again in a fresh process:
    every trial skipped, the report and cohort written, and neither dask nor distributed imported."""
    from tlem.output.batch import make_batch_folder
    from tlem.pipeline.batch import run_trial

    session = _session(tmp_path, ["0.60:0.80"])
    out = tmp_path / "batch"
    make_batch_folder(out)
    for spec in read_session(session):
        assert run_trial(spec, str(out))["status"] == "done"
    modules = tmp_path / "modules.json"
    done = subprocess.run(
        [sys.executable, "-c", SKIP_PROBE, str(modules), "batch", str(session), "--out", str(out)],
        capture_output=True,
        text=True,
        env=os.environ | {"OMP_NUM_THREADS": "1"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert "1 skipped" in done.stdout
    assert pd.read_csv(out / "batch_report.csv").status.tolist() == ["skipped"]
    assert json.loads(modules.read_text()) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers are forked from a fork server on Linux only")
def test_local_workers_start_with_a_trials_modules_imported():
    """A LocalCluster's workers are forked from the server that imported tlem's run (WORKER_PRELOAD) once; without it
    each worker imports them on its first trial. Their profiler is off."""
    from tlem.pipeline.cluster import WORKER_PRELOAD, dask_client

    client, cluster = dask_client(1, None)
    try:
        imported = client.run(lambda: [m for m in WORKER_PRELOAD if m not in sys.modules])
        profiling = client.run(lambda: __import__("dask").config.get("distributed.worker.profile.enabled"))
    finally:
        client.close()
        cluster.close()
    assert list(imported.values()) == [[]]
    assert list(profiling.values()) == [False]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the fork server is Linux's")
def test_a_cluster_whose_fork_server_fails_starts_spawned_workers(monkeypatch):
    import dask
    import distributed

    from tlem.pipeline import cluster as tlem_cluster

    real = distributed.LocalCluster
    methods = []

    def local_cluster(**kw):
        methods.append(dask.config.get("distributed.worker.multiprocessing-method"))
        if len(methods) == 1:
            raise RuntimeError("Nanny failed to start.")  # as LocalCluster says when the server died importing
        return real(n_workers=1, processes=False, dashboard_address=None)

    monkeypatch.setattr(distributed, "LocalCluster", local_cluster)
    client, cluster = tlem_cluster.dask_client(1, None)
    try:
        assert client.submit(sum, [1, 2]).result(timeout=30) == 3
    finally:
        client.close()
        cluster.close()
    assert methods == ["forkserver", "spawn"]


def test_the_report_says_which_cohort_plots_were_drawn(tmp_path, capsys):
    """The last lines name the cohort's figures, or say there are none (a session without a complete gait cycle
    draws none; it had said "mean ± SD plots" in every case)."""
    import pandas as pd

    from tlem.output.batch import REPORT_COLUMNS, print_report

    row = {"trial": "t1", "subject": "s1", "status": "done", "seconds": 1.0, "warnings": 0, "warning_messages": "",
           "verdict": "", "error": "", "folder": str(tmp_path / "t1"), "input_hash": "x"}  # fmt: skip
    report = pd.DataFrame([row], columns=list(REPORT_COLUMNS))
    (tmp_path / "cohort").mkdir()
    (tmp_path / "cohort" / "cycles.csv").write_text("trial\n")
    print_report(report, tmp_path, 1.0)
    assert "cohort/ (cycles.csv; no plots: no complete gait cycle in it)" in capsys.readouterr().out
    (tmp_path / "cohort" / "session.png").write_bytes(b"png")
    print_report(report, tmp_path, 1.0)
    assert "cohort/ (cycles.csv; mean ± SD plots session.png)" in capsys.readouterr().out


def test_a_failed_trial_whose_folder_keeps_an_earlier_result_says_so(tmp_path):
    """A trial that fails leaves its folder's earlier result as it is (nothing half-written replaces it); its row
    says that the folder holds an earlier result, so that the report does not pass it off as this run's."""
    from tlem.output.folders import MARKER
    from tlem.pipeline.batch import TrialSpec, run_trial

    out = tmp_path / "out"
    (out / "t1").mkdir(parents=True)
    (out / "t1" / MARKER).write_text(json.dumps({"command": "run"}))
    row = run_trial(TrialSpec(name="t1", subject="s", trial=tmp_path / "gone.trc"), str(out))
    assert row["status"] == "failed" and "no such file" in row["error"]
    assert "its folder keeps an earlier result, of other inputs or settings" in row["error"]
    fresh = run_trial(TrialSpec(name="t2", subject="s", trial=tmp_path / "gone.trc"), str(out))
    assert fresh["status"] == "failed" and "earlier result" not in fresh["error"]
