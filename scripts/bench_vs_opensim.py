#!/usr/bin/env python
"""Benchmark of ``tlem demo`` against OpenSim's whole chain on subject01, 0.5-2.5 s, in the same run (issue 31).

Issue 31 asks that ``tlem run`` on subject01 (0.5-2.5 s, every output including the plots) be at least 5x faster
than OpenSim's whole chain on the same walk. Two configurations run alternating, ``--repeat`` times each, each in
a fresh ``python`` process (its start-up and imports counted):

- **opensim**: OpenSim 4.6's chain as its example pipeline (``opensim-models``, ``Pipelines/Gait2392_Simbody``)
  runs it, one process, ``import opensim`` included: ScaleTool from ``subject01_Setup_Scale.xml`` (the generic
  model: ``data/models-opensim/gait2392_thelen2003muscle.osim``, the marker set
  ``opensim/gait2392_Scale_MarkerSet.xml``; the setup's ``gait2392_simbody.osim`` is not in ``../shared``),
  InverseKinematicsTool from ``subject01_Setup_IK.xml`` on the model just scaled, InverseDynamicsTool (the
  plates' ``subject01_walk1_grf.xml``, coordinates low-pass 6 Hz, muscles excluded), then two AnalyzeTool runs
  as the pipeline's ``setup_static_optimization.xml`` and ``subject01_Setup_JointReaction_from_SO.xml`` do them
  (their settings built here: ``../shared`` holds no ID, SO or JR setup): StaticOptimization (activation
  exponent 2, muscle force-length-velocity, the pelvis residuals ``opensim/gait2392_SO_Residual_Actuators.xml``,
  step interval 1) and JointReaction from its forces file (every joint, on the child body, in ground). The window
  is tlem's, 0.5-2.5 s, for IK, ID, SO and JR. Everything is written into a temporary folder; the chain checks
  that each output exists and prints the SO forces file's rows in the window, and its stages' times;
- **tlem**: ``python -m tlem.cli demo --time 0.5:2.5 --out TMP`` (the bundled subject01 walk, scaled from its
  static trial, every output: tables, the six plots, the viewer file), from this checkout (put first on
  ``PYTHONPATH``), run once untimed first (numba compiles its kernels into the tree's ``__pycache__``).

What differs (so that the ratio is read fairly): OpenSim's chain writes its tables only (no plots, no viewer file,
no plausibility checks, no feasibility LP, no ligaments); its SO shares the moments among gait2392's 92 muscles,
tlem's among 332 TLEM 2.0 muscle elements; OpenSim resamples the filtered coordinates (ID, SO and JR at 0.016 s
steps, 0.492-2.492 s: 126 frames, 125 in the window), tlem analyses the trial's 121 frames at 60 Hz. Both scale
from the static trial and skip RRA (OpenSim's own reference results were made from RRA kinematics and the
RRA-adjusted model). The chain's IK agrees with the shipped ``reference/subject01_walk1_ik.mot`` within 0.3-0.7 deg
RMS in the sagittal angles (the scaled model is not the shipped one bit for bit).

Printed per configuration: the wall time's minimum and median, the least CPU time (user + system of the process
and its children, from ``resource.getrusage(RUSAGE_CHILDREN)`` deltas; the plots drawn in a forked process are
counted), the ratio OpenSim / tlem of the wall minimum and of the median, the load average before and after, the
number of CPUs. ``OMP_NUM_THREADS`` is 1 unless set (both chains are single-threaded otherwise). On a shared
machine the figures are only as good as the load was low: compare the two rows of one run.

Skips (exit 0, a message) when ``opensim`` is not importable or ``../shared`` is missing.

Usage: ``python scripts/bench_vs_opensim.py [--repeat 3] [--json FILE] [--shared ../shared] [--keep]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time as clock
from pathlib import Path

from bench_startup import timed  # scripts/ is first on sys.path when a bench runs

ROOT = Path(__file__).resolve().parents[1]
WINDOW = (0.5, 2.5)  # s, as tlem demo --time 0.5:2.5
LOWPASS_HZ = 6.0  # OpenSim's coordinates filter for ID, SO and JR
TRIAL = Path("data") / "gait" / "opensim-subject01"
GENERIC = Path("data") / "models-opensim" / "gait2392_thelen2003muscle.osim"
OUTPUTS = (("IK", "ik"), ("ID", "id"), ("SO forces", "so_forces"), ("JR", "jr"))


def default_shared() -> Path | None:
    """``../shared`` beside the checkout; a worktree (``../wt/NAME``) looks one folder further up."""
    for base in (ROOT.parent, ROOT.parent.parent):
        if (base / "shared" / TRIAL).is_dir():
            return base / "shared"
    return None


# ---------------------------------------------------------------------------------------------------------------
# OpenSim's chain, run in its own process: ``python bench_vs_opensim.py --chain SHARED OUT START STOP``


def opensim_chain(shared: Path, out: Path, start: float, stop: float) -> dict:
    """Scale, IK, ID, SO and JR with OpenSim into ``out``; returns the stages' times (s) and the outputs' rows."""
    t0 = clock.perf_counter()
    import opensim as osim

    times = {"import": clock.perf_counter() - t0}
    trial = shared / TRIAL
    out.mkdir(parents=True, exist_ok=True)

    def stage(name: str, since: float) -> float:
        now = clock.perf_counter()
        times[name] = now - since
        return now

    # scale: the example's setup, its files named absolutely (the setup's folder is read-only)
    t = clock.perf_counter()
    scale = osim.ScaleTool(str(trial / "subject01_Setup_Scale.xml"))
    scale.setPathToSubject("")
    scale.getGenericModelMaker().setModelFileName(str(shared / GENERIC))
    scale.getGenericModelMaker().setMarkerSetFileName(str(trial / "opensim" / "gait2392_Scale_MarkerSet.xml"))
    scaler = scale.getModelScaler()
    scaler.setMarkerFileName(str(trial / "subject01_static.trc"))
    scaler.setOutputModelFileName(str(out / "subject01_scaledOnly.osim"))
    scaler.setOutputScaleFileName(str(out / "subject01_scaleSet_applied.xml"))
    placer = scale.getMarkerPlacer()
    placer.setMarkerFileName(str(trial / "subject01_static.trc"))
    placer.setOutputModelFileName(str(out / "subject01_simbody.osim"))
    placer.setOutputMotionFileName(str(out / "subject01_static_output.mot"))
    if not scale.run():
        raise RuntimeError("OpenSim's ScaleTool failed")
    model_file = out / "subject01_simbody.osim"
    t = stage("scale", t)

    # inverse kinematics: the example's setup on the model just scaled, over tlem's window
    ik = osim.InverseKinematicsTool(str(trial / "subject01_Setup_IK.xml"))
    ik.set_model_file(str(model_file))
    ik.setMarkerDataFileName(str(trial / "subject01_walk1.trc"))
    ik.setResultsDir(str(out))
    ik.setOutputMotionFileName(str(out / "subject01_walk1_ik.mot"))
    ik.setStartTime(start)
    ik.setEndTime(stop)
    if not ik.run():
        raise RuntimeError("OpenSim's InverseKinematicsTool failed")
    motion = out / "subject01_walk1_ik.mot"
    t = stage("ik", t)

    # the plates' loads, their data file named absolutely
    loads = osim.ExternalLoads(str(trial / "subject01_walk1_grf.xml"), True)
    loads.setDataFileName(str(trial / "subject01_walk1_grf.mot"))
    loads_file = out / "subject01_walk1_grf.xml"
    loads.printToXML(str(loads_file))

    # inverse dynamics
    idt = osim.InverseDynamicsTool()
    idt.setName("subject01")
    idt.setModelFileName(str(model_file))
    idt.setCoordinatesFileName(str(motion))
    idt.setExternalLoadsFileName(str(loads_file))
    idt.setLowpassCutoffFrequency(LOWPASS_HZ)
    idt.setStartTime(start)
    idt.setEndTime(stop)
    excluded = osim.ArrayStr()
    excluded.append("Muscles")
    idt.setExcludedForces(excluded)
    idt.setResultsDir(str(out))
    idt.setOutputGenForceFileName("inverse_dynamics.sto")
    idt.printToXML(str(out / "setup_id.xml"))
    if not osim.InverseDynamicsTool(str(out / "setup_id.xml")).run():
        raise RuntimeError("OpenSim's InverseDynamicsTool failed")
    t = stage("id", t)

    def analyze(name: str, analysis) -> None:
        tool = osim.AnalyzeTool()
        tool.setName("subject01")
        tool.setModelFilename(str(model_file))
        tool.setReplaceForceSet(False)
        residuals = osim.ArrayStr()
        residuals.append(str(trial / "opensim" / "gait2392_SO_Residual_Actuators.xml"))
        tool.setForceSetFiles(residuals)
        tool.setResultsDir(str(out))
        tool.setInitialTime(start)
        tool.setFinalTime(stop)
        tool.setCoordinatesFileName(str(motion))
        tool.setLowpassCutoffFrequency(LOWPASS_HZ)
        tool.setExternalLoadsFileName(str(loads_file))
        analysis.setStartTime(start)
        analysis.setEndTime(stop)
        analysis.setStepInterval(1)
        analysis.setInDegrees(True)
        tool.getAnalysisSet().cloneAndAppend(analysis)
        setup = out / f"setup_{name}.xml"
        tool.printToXML(str(setup))
        if not osim.AnalyzeTool(str(setup)).run():  # as from a setup file: the model and its residuals loaded
            raise RuntimeError(f"OpenSim's AnalyzeTool ({name}) failed")

    so = osim.StaticOptimization()
    so.setName("StaticOptimization")
    so.setUseModelForceSet(True)
    so.setActivationExponent(2.0)
    so.setUseMusclePhysiology(True)
    analyze("so", so)
    forces = out / "subject01_StaticOptimization_force.sto"
    t = stage("so", t)

    jr = osim.JointReaction()
    jr.setName("JointReaction")
    jr.setForcesFileName(str(forces))
    for setter, value in ((jr.setJointNames, "all"), (jr.setOnBody, "child"), (jr.setInFrame, "ground")):
        names = osim.ArrayStr()
        names.append(value)
        setter(names)
    analyze("jr", jr)
    t = stage("jr", t)

    rows = {}
    for key, path in (
        ("ik", motion),
        ("id", out / "inverse_dynamics.sto"),
        ("so_forces", forces),
        ("jr", out / "subject01_JointReaction_ReactionLoads.sto"),
    ):
        if not path.is_file():
            raise RuntimeError(f"OpenSim's chain wrote no {path.name}")
        table = osim.TimeSeriesTable(str(path))
        times_s = table.getIndependentColumn()
        rows[key] = sum(1 for x in times_s if start - 1e-6 <= x <= stop + 1e-6)
        rows[f"{key}_all"] = len(times_s)  # the filtered coordinates are resampled (SO, JR: 0.492-2.492 s)
        if key == "so_forces":
            rows["so_columns"] = table.getNumColumns()
    if rows["so_forces"] == 0:
        raise RuntimeError("OpenSim's static optimisation wrote no rows in the window")
    times["total"] = clock.perf_counter() - t0
    return {"times": times, "rows": rows}


# ---------------------------------------------------------------------------------------------------------------
# the bench


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", type=Path, help="save the numbers into this file")
    parser.add_argument("--shared", type=Path, help="the shared folder (default ../shared beside the checkout)")
    parser.add_argument("--keep", action="store_true", help="keep the runs' outputs (default: removed at the end)")
    parser.add_argument("--chain", nargs=4, metavar=("SHARED", "OUT", "START", "STOP"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.chain:  # the child process: OpenSim's chain, its result as the last line of stdout
        shared, out, start, stop = args.chain
        result = opensim_chain(Path(shared), Path(out), float(start), float(stop))
        print(json.dumps(result))
        return 0

    shared = args.shared or default_shared()
    if shared is None or not (shared / TRIAL / "subject01_Setup_Scale.xml").is_file():
        print(f"skipped: the shared folder with {TRIAL} is missing (--shared)")
        return 0
    if not (shared / GENERIC).is_file():
        print(f"skipped: the generic gait2392 model {shared / GENERIC} is missing")
        return 0
    out = Path(tempfile.mkdtemp(prefix="bench-vs-opensim-"))
    cwd = out / "cwd"  # an empty folder: `python -m` puts the current folder first on sys.path (opensim.log here)
    cwd.mkdir()
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)

    def probe(code: str) -> subprocess.CompletedProcess:  # what the configurations' processes will import
        return subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True)

    version = probe("import opensim; print(opensim.__version__)")
    if version.returncode != 0:
        print("skipped: opensim is not importable here (pip install opensim: the dev extra)")
        shutil.rmtree(out, ignore_errors=True)
        return 0
    opensim_version = version.stdout.strip()
    where = probe("import tlem; print(tlem.__file__)").stdout.strip()
    print(f"opensim {opensim_version}; tlem from {where}; shared: {shared}")

    load_before = os.getloadavg()
    span = f"{WINDOW[0]}:{WINDOW[1]}"

    def tlem_args(folder: str) -> list[str]:
        return ["-m", "tlem.cli", "demo", "--time", span, "--out", str(out / folder)]

    def chain_args(folder: str) -> list[str]:
        return [str(Path(__file__).resolve()), "--chain", str(shared), str(out / folder), *map(str, WINDOW)]

    timed(tlem_args("tlem-warm"), env, cwd)  # numba's kernels compiled (or loaded), untimed
    runs = {"opensim": [], "tlem": []}
    chains = []
    for k in range(args.repeat):  # alternating, so that a change in the machine's load hits both alike
        seconds, cpu, stdout = timed(chain_args(f"opensim-{k}"), env, cwd)
        runs["opensim"].append((seconds, cpu))
        chains.append(json.loads(stdout.strip().splitlines()[-1]))
        seconds, cpu, _ = timed(tlem_args(f"tlem-{k}"), env, cwd)
        runs["tlem"].append((seconds, cpu))
        print(f"repeat {k + 1}/{args.repeat}: opensim {runs['opensim'][-1][0]:.2f} s, tlem {seconds:.2f} s")
    load_after = os.getloadavg()
    if args.keep:
        print(f"outputs kept in {out}")
    else:
        shutil.rmtree(out, ignore_errors=True)

    summary = {}
    for name, values in runs.items():
        wall = [w for w, _ in values]
        summary[name] = {
            "wall_min_s": min(wall),
            "wall_median_s": statistics.median(wall),
            "cpu_min_s": min(c for _, c in values),
            "wall_s": wall,
            "cpu_s": [c for _, c in values],
        }
    ratio_min = summary["opensim"]["wall_min_s"] / summary["tlem"]["wall_min_s"]
    ratio_median = summary["opensim"]["wall_median_s"] / summary["tlem"]["wall_median_s"]
    stages = {key: min(c["times"][key] for c in chains) for key in chains[0]["times"]}

    print(f"\nsubject01 {WINDOW[0]}-{WINDOW[1]} s, whole chain in a fresh process; {args.repeat} repeats, alternating")
    print(f"{'':44s} {'wall min':>9s} {'median':>7s} {'CPU min':>8s}")
    labels = {
        "opensim": f"OpenSim {opensim_version}: scale, IK, ID, SO, JR (s)",
        "tlem": f"tlem demo --time {span}, every output (s)",
    }
    for name, label in labels.items():
        s = summary[name]
        print(f"{label:44s} {s['wall_min_s']:9.2f} {s['wall_median_s']:7.2f} {s['cpu_min_s']:8.2f}")
    print(f"{'ratio OpenSim / tlem (wall)':44s} {ratio_min:9.2f} {ratio_median:7.2f}   (issue 31: >= 5)")
    print(
        "OpenSim's stages, least of the repeats (s): "
        + ", ".join(f"{key} {value:.2f}" for key, value in stages.items())
    )
    rows = chains[-1]["rows"]
    print(
        "OpenSim's outputs, rows in the window (in the file): "
        + ", ".join(f"{label} {rows[key]} ({rows[key + '_all']})" for label, key in OUTPUTS)
        + f"; SO forces {rows['so_columns']} columns"
    )
    print(
        f"load average (1, 5, 15 min): before {' '.join(f'{x:.2f}' for x in load_before)}, "
        f"after {' '.join(f'{x:.2f}' for x in load_after)} on {os.cpu_count()} CPUs"
    )
    if args.json:
        record = {
            "window_s": list(WINDOW),
            "repeat": args.repeat,
            "opensim_version": opensim_version,
            "tlem": where,
            "runs": summary,
            "ratio_wall_min": ratio_min,
            "ratio_wall_median": ratio_median,
            "opensim_stages_min_s": stages,
            "opensim_rows": rows,
            "load_before": list(load_before),
            "load_after": list(load_after),
            "cpu_count": os.cpu_count(),
        }
        args.json.write_text(json.dumps(record, indent=2) + "\n")
        print(f"saved {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
