#!/usr/bin/env python
"""Benchmark of ``tlem batch``: throughput of short trials with 1 and 2 Dask workers, and a plain loop.

The trials are 8 windows of the bundled subject01 walk (``--window`` s each, default 0.5 s: 30 frames,
every stage), one subject. Measured in the same run:

- **baseline**: a plain loop in one fresh process (``python -c``): ``run_gait`` + ``write_results`` per
  trial (each trial scales the model again), the process's start-up (imports, numba's cached kernels)
  counted once;
- **1 worker**, **2 workers**: ``tlem batch SESSION --workers N`` in a fresh process (a new ``LocalCluster``: processes,
  one thread each, forked from a server that imports a trial's modules beside the command's own imports; the
  subject's model scaled once per worker and shared by its trials); the wall time includes the process's start-up,
  the cluster's and the cohort tables and plots, as the loop's includes its start-up.

Printed: wall time, wall time per trial (start-up included), trials/min, speed-up against the loop and
against 1 worker (goal >= 1.7x with 2 workers on 2 cores), each trial's own time as its task measured
it, and how often the model was scaled (``summary.json``: ``timing.scaling.frames``). Each configuration
writes into a new folder (nothing is skipped). The load average before and after is printed: on a
shared machine the figures are only as good as the load was low.

Usage: ``python scripts/bench_batch.py [--trials 8] [--window 0.5] [--plots all|summary|none]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time as clock
from importlib import resources
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import pandas as pd  # noqa: E402

from tlem.output.plotting import DEFAULT_PLOTS, PLOTS  # noqa: E402

EXAMPLE = Path(str(resources.files("tlem") / "data" / "examples" / "opensim-subject01"))
FIRST, LAST = 0.60, 2.40  # s: the walk's frames with markers and forces


def session(folder: Path, trials: int, window: float) -> Path:
    step = (LAST - window - FIRST) / max(trials - 1, 1)
    lines = [
        "[defaults]",
        f'static = "{EXAMPLE / "subject01_static.trc"}"',
        "mass = 72.6",
        "height = 1.80",
        f'trial = "{EXAMPLE / "subject01_walk1.trc"}"',
        'subject = "subject01"',
        "",
    ]
    for k in range(trials):
        start = FIRST + k * step
        lines += ["[[trial]]", f'name = "w{k}"', f'time = "{start:.3f}:{start + window:.3f}"', ""]
    path = folder / "session.toml"
    path.write_text("\n".join(lines))
    return path


LOOP = """
import sys, time
t0 = time.perf_counter()
from tlem.output.gait import write_results
from tlem.pipeline.batch import read_session
from tlem.pipeline.gait import run_gait
for spec in read_session(sys.argv[1]):
    t = time.perf_counter()
    results = run_gait(spec.trial, progress=False, **spec.run_arguments())
    w = time.perf_counter()
    write_results(results, sys.argv[2] + "/" + spec.name, plots=sys.argv[3])
    print(spec.name, time.perf_counter() - t, time.perf_counter() - w, flush=True)
print("total", time.perf_counter() - t0)
"""


def scalings(folder: Path) -> int:
    """How many of the trials in ``folder`` scaled the model themselves."""
    return sum(json.loads(p.read_text())["timing"]["scaling"]["frames"] for p in folder.glob("*/summary.json"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--window", type=float, default=0.5, help="s of walking per trial")
    parser.add_argument("--plots", choices=tuple(PLOTS), default=DEFAULT_PLOTS, help="the figures each trial draws")
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="tlem-bench-batch-") as tmp:
        tmp = Path(tmp)
        path = session(tmp, args.trials, args.window)
        t0 = clock.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", LOOP, str(path), str(tmp / "loop"), args.plots],
            capture_output=True,
            text=True,
            check=True,
        )
        loop_wall = clock.perf_counter() - t0
        loop_trials = [float(line.split()[1]) for line in done.stdout.splitlines() if line.startswith("w")]
        loop_writing = [float(line.split()[2]) for line in done.stdout.splitlines() if line.startswith("w")]
        rows = [("plain loop (1 process)", loop_wall, loop_trials, scalings(tmp / "loop"))]
        for workers in (1, 2):
            folder = tmp / f"dask{workers}"
            command = ["-m", "tlem.cli", "batch", str(path), "--out", str(folder), "--workers", str(workers)]
            t0 = clock.perf_counter()
            subprocess.run([sys.executable, *command, "--plots", args.plots], capture_output=True, check=True)
            wall = clock.perf_counter() - t0
            report = pd.read_csv(folder / "batch_report.csv")
            assert (report["status"] == "done").all(), report
            rows.append(
                (f"tlem batch, {workers} worker{'s' * (workers > 1)}", wall, list(report["seconds"]), scalings(folder))
            )
    load_after = os.getloadavg()
    print(
        f"tlem batch benchmark: {args.trials} trials of {args.window:g} s (subject01, one subject), --plots {args.plots}, "
        f"{os.cpu_count()} CPUs; load average (1 min) {load_before[0]:.1f} before, {load_after[0]:.1f} after"
    )
    print(
        f"{'configuration':26s} {'wall s':>8s} {'s/trial':>8s} {'trials/min':>11s} {'vs loop':>8s} "
        f"{'vs 1 worker':>12s} {'scalings':>9s}   per-trial task s (min / median / max)"
    )
    one = rows[1][1]
    for name, wall, per_trial, scaled in rows:
        per_trial = sorted(per_trial)
        print(
            f"{name:26s} {wall:8.1f} {wall / args.trials:8.2f} {60 * args.trials / wall:11.1f} "
            f"{loop_wall / wall:7.2f}x {one / wall:11.2f}x {scaled:9d}   "
            f"{per_trial[0]:.2f} / {per_trial[len(per_trial) // 2]:.2f} / {per_trial[-1]:.2f}"
        )
    writing = sorted(loop_writing)[len(loop_writing) // 2]
    print(
        f"plain loop, per trial (median): {sorted(loop_trials)[len(loop_trials) // 2]:.2f} s, of which "
        f"write_results (tables, plots, viewer file) {writing:.2f} s"
    )
    per_trial, over_loop = rows[2][1] / args.trials, loop_wall / rows[2][1]
    print(
        f"issue 31's goals with 2 workers: <= 1 s per trial {'met' if per_trial <= 1.0 else 'NOT met'} "
        f"({per_trial:.2f} s), >= 1.7x the plain loop {'met' if over_loop >= 1.7 else 'NOT met'} ({over_loop:.2f}x); "
        f"over 1 worker {one / rows[2][1]:.2f}x"
    )


if __name__ == "__main__":
    main()
