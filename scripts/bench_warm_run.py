#!/usr/bin/env python
"""Benchmark of the floor of ``tlem run``: the demo's run in a process that has already imported everything and run
once, against the same run as a fresh command, in one run of this script.

Issue 31 asks for ``tlem run`` on subject01 (0.5-2.5 s, every output including the plots) in at most 2.0 s of wall
time. A fresh command pays for Python's start and the imports; a resident process (a server the command hands its
arguments to) would not. What such a process could reach is measured here, in this process, after one untimed run
(numba's kernels loaded, matplotlib's font cache read, first-call costs paid):

- **compute**: :func:`tlem.pipeline.gait.run_gait` (reading, scaling, inverse kinematics and dynamics, paths, load
  sharing, feasibility, contact forces);
- **write, plots all / summary / none**: :func:`tlem.output.gait.write_results` with each ``--plots`` choice (the
  figures drawn in two processes where a core is free, as a run draws them);

and beside them, in fresh processes, ``tlem demo --time 0.5:2.5 --plots all`` and ``--plots none``, and a process
that only imports what a run imports. ``--repeat`` times each, alternating; the wall time's minimum and median and
the least CPU time (user + system, children included) are printed with the load average before and after.

Usage: ``OMP_NUM_THREADS=1 python scripts/bench_warm_run.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time as clock
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

GOAL_S = 2.0  # issue 31: tlem run on subject01, 0.5-2.5 s, every output, wall time
WINDOW = "0.5:2.5"
RUN_IMPORTS = (
    "import tlem.commands.run, tlem.pipeline.gait, tlem.output.gait; from tlem.output.plotting import pyplot; pyplot()"
)


def cpu() -> float:
    """CPU seconds (user + system) of this process and of its children waited for."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def timed(job) -> tuple[float, float]:
    c0, t0 = cpu(), clock.perf_counter()
    job()
    return clock.perf_counter() - t0, cpu() - c0


def command(args: list[str]) -> None:
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    load_before = os.getloadavg()

    from tlem.commands.demo import demo_trial
    from tlem.output.gait import write_results
    from tlem.pipeline.gait import run_gait
    from tlem.pipeline.time_window import parse_time_window

    trial = demo_trial()
    window = parse_time_window(WINDOW, "--time")
    out = Path(tempfile.mkdtemp(prefix="bench-warm-run-"))
    tlem = str(Path(sys.executable).with_name("tlem"))
    results = run_gait(**trial, time_range=window, progress=False)  # untimed: first-call costs
    write_results(results, out / "warm-up", plots="all")
    counter = iter(range(10**6))

    def folder() -> Path:
        return out / f"run{next(counter)}"

    holder = {}
    jobs = {
        "compute (run_gait)": lambda: holder.update(r=run_gait(**trial, time_range=window, progress=False)),
        "write, plots all": lambda: write_results(holder["r"], folder(), plots="all"),
        "write, plots summary": lambda: write_results(holder["r"], folder(), plots="summary"),
        "write, plots none": lambda: write_results(holder["r"], folder(), plots="none"),
        "fresh process: imports of a run": lambda: command([sys.executable, "-c", RUN_IMPORTS]),
        "fresh process: tlem demo, plots all": lambda: command(
            [tlem, "demo", "--time", WINDOW, "--plots", "all", "--out", str(folder())]
        ),
        "fresh process: tlem demo, plots none": lambda: command(
            [tlem, "demo", "--time", WINDOW, "--plots", "none", "--out", str(folder())]
        ),
    }
    times = {name: [] for name in jobs}
    for _ in range(args.repeat):
        for name, job in jobs.items():
            times[name].append(timed(job))
    load_after = os.getloadavg()

    def row(label: str, samples) -> None:
        wall = [w for w, _ in samples]
        print(f"{label:40s} {min(wall):8.2f} {statistics.median(wall):7.2f} {min(c for _, c in samples):7.2f}")

    print(f"subject01 {WINDOW} s ({results.coordinates.shape[0]} frames); {args.repeat} repeats, alternating")
    print(f"{'':40s} {'wall min':>8s} {'median':>7s} {'CPU min':>7s}")
    for name, samples in times.items():
        row(name, samples)
    warm = {
        choice: [
            (c[0] + w[0], c[1] + w[1])
            for c, w in zip(times["compute (run_gait)"], times[f"write, plots {choice}"], strict=True)
        ]
        for choice in ("all", "summary", "none")
    }
    for choice, samples in warm.items():
        row(f"warm process, whole run, plots {choice}", samples)
    best = min(w for w, _ in warm["all"])
    print(
        f"issue 31's goal: tlem run <= {GOAL_S:.1f} s wall with every output; a warm process's whole run: {best:.2f} s "
        f"({'met' if best <= GOAL_S else 'not met'}); a fresh command: "
        f"{min(w for w, _ in times['fresh process: tlem demo, plots all']):.2f} s"
    )
    print(
        f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load_before)}, "
        f"after {' '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} cores; folders in {out}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
