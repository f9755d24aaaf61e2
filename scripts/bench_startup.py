#!/usr/bin/env python
"""Benchmark of the command line's start-up and of the whole demo run, before and after, in fresh processes.

Two source trees run side by side, alternating, each in its own ``python`` process:

- **baseline**: ``tlem`` and ``muscles`` as they were at ``--baseline`` (a git revision, default main before
  issue 31), unpacked by ``git archive`` into a temporary folder put first on ``PYTHONPATH``;
- **now**: the working tree (the installed package).

Measured per tree (``--repeat`` times; the wall time's minimum and median, and the least CPU time, user + system
of the process and its children, which a loaded machine disturbs less than the wall time):

- ``tlem --help``: the wall time of the process (Python's start, the imports of every command's parser);
- ``tlem demo --time 1.0:1.4``: the imports of a short run, from ``python -X importtime`` (the cumulative time of
  each heavy package a run may import, and the modules it imports at all: meshcat, dask, matplotlib.pyplot ...);
- ``tlem demo``: the wall time of the whole demo run (subject01, 0-2.5 s, every output including the plots).

Each tree runs the demo once untimed first (numba compiles the kernels into the tree's ``__pycache__`` on its
first run). The load average before and after is printed: on a shared machine the figures are only as good as
the load was low.

Usage: ``OMP_NUM_THREADS=1 python scripts/bench_startup.py [--repeat 3] [--baseline a80b552] [--no-demo]``.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time as clock
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "a80b552"  # main before issue 31
HEAVY = (
    "matplotlib",
    "matplotlib.pyplot",
    "meshcat",
    "IPython",
    "dask",
    "distributed",
    "trimesh",
    "pandas",
    "scipy.signal",
    "numba",
    "pinocchio",
)


def baseline_tree(revision: str) -> Path:
    folder = Path(tempfile.mkdtemp(prefix="bench-startup-"))
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "tlem", "muscles"], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def environment(tree: Path | None) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


# the processes run in an empty folder: `python -m` puts the current folder first on sys.path, before PYTHONPATH
CWD = tempfile.mkdtemp(prefix="bench-startup-cwd-")


def timed(args: list[str], env: dict, cwd=CWD) -> tuple[float, float, str]:
    """(wall s, CPU s: user + system of the process and its children, stdout) of ``python ARGS`` in ``cwd``; a
    failing process ends the bench with its output's tail."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = clock.perf_counter()
    done = subprocess.run([sys.executable, *args], env=env, capture_output=True, text=True, cwd=cwd)
    seconds = clock.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.stderr.write(done.stdout[-4000:] + done.stderr[-4000:])
        raise SystemExit(f"failed ({done.returncode}): python {' '.join(args)}")
    return seconds, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), done.stdout


def wall(args: list[str], env: dict) -> tuple[float, float]:
    """(wall s, CPU s) of ``python ARGS`` (:func:`timed`)."""
    return timed(args, env)[:2]


def import_times(args: list[str], env: dict) -> dict[str, float]:
    """Cumulative import time (s) of each module imported, from ``python -X importtime``."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", *args], env=env, check=True, capture_output=True, text=True, cwd=CWD
    )
    out = {}
    for line in done.stderr.splitlines():
        m = re.match(r"import time:\s+\d+ \|\s+(\d+) \|\s+(\S+)$", line)
        if m:
            out.setdefault(m.group(2), int(m.group(1)) / 1e6)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default=BASELINE, help="git revision of the baseline (default %(default)s)")
    parser.add_argument("--no-demo", action="store_true", help="skip the whole demo runs (the start-up only)")
    args = parser.parse_args(argv)
    load_before = os.getloadavg()
    trees = {"baseline": environment(baseline_tree(args.baseline)), "now": environment(None)}
    for name, env in trees.items():  # each tree's tlem is the one imported
        where = subprocess.run(
            [sys.executable, "-c", "import tlem; print(tlem.__file__)"],
            env=env,
            cwd=CWD,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.strip()
        print(f"{name}: {where}")
    out = Path(tempfile.mkdtemp(prefix="bench-startup-out-"))
    help_args = ["-m", "tlem.cli", "--help"]
    short = ["-m", "tlem.cli", "demo", "--time", "1.0:1.4", "--out"]
    demo = ["-m", "tlem.cli", "demo", "--out"]
    for name, env in trees.items():  # numba's kernels compiled (or loaded) once per tree, untimed
        wall(short + [str(out / f"warm-{name}")], env)
    times = {name: {"help": [], "demo": []} for name in trees}
    imports = {}
    for k in range(args.repeat):
        for name, env in trees.items():  # alternating, so that a change in the machine's load hits both alike
            times[name]["help"].append(wall(help_args, env))
            if not args.no_demo:
                times[name]["demo"].append(wall(demo + [str(out / f"demo-{name}-{k}")], env))
    for name, env in trees.items():
        imports[name] = import_times(short + [str(out / f"imports-{name}")], env)
    load_after = os.getloadavg()

    print(
        f"start-up and the whole demo run; {args.repeat} repeats, alternating, fresh processes; "
        f"baseline: {args.baseline}"
    )
    print(
        f"{'':30s} {'baseline wall min':>17s} {'median':>7s} {'CPU min':>8s} {'now wall min':>13s} {'median':>7s} "
        f"{'CPU min':>8s}"
    )
    rows = [("tlem --help (s)", "help")] + ([] if args.no_demo else [("tlem demo, whole run (s)", "demo")])
    for label, key in rows:
        cells = []
        for name in trees:
            w, c = [t[0] for t in times[name][key]], [t[1] for t in times[name][key]]
            cells.append(f"{min(w):{17 if name == 'baseline' else 13}.3f} {statistics.median(w):7.3f} {min(c):8.3f}")
        print(f"{label:30s} {cells[0]} {cells[1]}")
    print("\nimports of `tlem demo --time 1.0:1.4` (python -X importtime, cumulative s; - : not imported)")
    print(f"{'module':34s} {'baseline':>12s} {'now':>9s}")
    for module in HEAVY:
        cells = [f"{imports[n][module]:.3f}" if module in imports[n] else "-" for n in trees]
        print(f"{module:34s} {cells[0]:>12s} {cells[1]:>9s}")
    for n in trees:
        top = [m for m in imports[n] if "." not in m]
        print(f"{n}: {len(imports[n])} modules imported, {sum(imports[n][m] for m in top):.2f} s at top level")
    print(
        f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load_before)}, "
        f"after {' '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} cores"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
