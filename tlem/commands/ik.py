"""``tlem ik``: inverse kinematics of a trial on a scaled model (see :mod:`tlem.stages.inverse_kinematics`)."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
from pathlib import Path

import numpy as np

from tlem.commands.options import WEIGHT_HELP, add_output_options, marker_weights, output_folder
from tlem.errors import TlemError
from tlem.pipeline.settings import IK_FLAG_MM, RunSettings
from tlem.pipeline.time_window import TIME_HELP, deprecated_form, parse_time_window


def fit_window(args) -> tuple[float | None, float | None]:
    """(first, last) time to fit, s, None for an open side: ``--time START:STOP`` (either side may be left
    empty), or the old ``--start``/``--end`` (taken for one release, with a note on stderr)."""
    if args.start is not None or args.end is not None:
        if args.time is not None:
            raise TlemError("give the window once: --time START:STOP (--start and --end are its deprecated form)")
        deprecated_form("`tlem ik --start/--end`", "--time START:STOP")
        if args.start is not None and args.end is not None and not args.end > args.start:
            raise TlemError(f"--end must be after --start, got --start {args.start:g} --end {args.end:g}")
        return args.start, args.end
    window = parse_time_window(args.time, open_ends=True)
    if window is None:
        return None, None
    return tuple(t if np.isfinite(t) else None for t in window)


def run(args) -> int:
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from tlem.output.inverse_kinematics import write_ik_results
    from tlem.output.osim import table_model_header
    from tlem.pipeline.ik import parse_locks, run_ik
    from tlem.stages.ik_setup import describe

    console = Console()
    window = fit_window(args)  # before anything is read
    if args.max_iterations < 1:  # 0 or fewer fitted nothing and wrote the first guess (245 mm RMS) as a result
        raise TlemError(
            f"--max-iterations must be at least 1 (Gauss-Newton steps per frame), not {args.max_iterations}"
        )
    if not (np.isfinite(args.marker_cutoff) and args.marker_cutoff >= 0):
        raise TlemError(f"--marker-cutoff must be a frequency >= 0 Hz (0: no filter), not {args.marker_cutoff:g}")
    if not Path(args.model).exists():
        raise TlemError("no such model folder (make one with `tlem scale`)", args.model)
    output_folder(args, args.trial, args.model, args.markerset, args.ik_setup)  # before the computation
    locked = parse_locks(args.lock)
    bar = Progress(
        TextColumn("inverse kinematics"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} frames"),
        TimeRemainingColumn(),
        console=console,
        transient=True,
    )
    task = None

    def tick(i, n):  # a bar only for long trials (200 frames or more)
        nonlocal task
        if n >= 200:
            if task is None:
                bar.start()
                task = bar.add_task("ik", total=n)
            bar.update(task, completed=i)

    try:
        ik = run_ik(
            args.trial,
            args.model,
            markerset=args.markerset,
            weights=marker_weights(args.weight),
            ik_setup=args.ik_setup,
            time_range=window,
            locked_deg=locked,
            limit_margin_deg=args.limit_margin,
            marker_cutoff_hz=args.marker_cutoff,
            max_iterations=args.max_iterations,
            flag_mm=args.flag,
            progress=tick,
        )
    finally:
        bar.stop()
    report, n = ik.report, ik.frames
    out = write_ik_results(ik.result, Path(args.out), report, args.flag, model_header=table_model_header(ik.model))
    console.print(
        f"{n} frames, {len(ik.placement.names)} markers: RMS residual median {report['rms_mm']['median']:.1f} mm, "
        f"largest {report['rms_mm']['max']:.1f} mm; {len(report['flagged_frames'])} frames above {args.flag:g} mm; "
        f"{n / ik.seconds:.0f} frames/s"
    )
    if ik.left_out["not_in_model"]:
        console.print(f"markers not used: {', '.join(ik.left_out['not_in_model'])}")
    for note in ik.notes:
        console.print(f"warning: {note}")
    for line in describe(ik.setup_notes) if ik.setup_notes is not None else []:
        console.print(line, highlight=False, markup=False)
    console.print(f"wrote {out} (coordinates.mot, residuals.sto, marker_residuals.csv, report.md, ik.png)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "ik",
        description="Joint angles from markers on a scaled model (weighted least squares over 21 DOF, OpenSim's IK objective); --weight or an OpenSim IK set-up (--ik-setup) set marker and coordinate tasks; writes coordinates.mot, residuals and a report.",
        help="inverse kinematics: joint angles from markers (weighted least squares)",
    )
    p.add_argument("trial", help="trial with markers (.trc, .c3d, .csv)")
    p.add_argument("--model", required=True, help="scaled model folder from `tlem scale`")
    p.add_argument("--out", required=True, help="folder to write the results into")
    p.add_argument(
        "--markerset",
        default=None,
        help="restrict to / reweight by this marker set (name or TOML); default: the model's markers",
    )
    p.add_argument(
        "--flag",
        type=float,
        default=IK_FLAG_MM,
        help="flag frames whose RMS residual exceeds this, mm (default %(default)s)",
    )
    p.add_argument(
        "--time",
        metavar="START:STOP",
        default=None,
        help=f"fit only this time window, {TIME_HELP}; either side may be left empty (1.2: from 1.2 s on)",
    )
    p.add_argument("--start", type=float, default=None, help="deprecated: use --time START:")
    p.add_argument("--end", type=float, default=None, help="deprecated: use --time :STOP")
    p.add_argument(
        "--lock",
        action="append",
        metavar="COORD=DEG",
        help="hold a joint coordinate at a value, e.g. --lock subtalar_angle_r=0; repeatable",
    )
    p.add_argument(
        "--limit-margin",
        type=float,
        default=RunSettings.ik_limit_margin_deg,
        metavar="DEG",
        help="widen every joint range by DEG on both sides (default %(default)s, as `tlem run`: the model's "
        "Boone & Azen active ranges are exceeded in weight-bearing gait; 0 keeps them)",
    )
    p.add_argument(
        "--marker-cutoff",
        type=float,
        default=RunSettings.marker_cutoff_hz,
        metavar="HZ",
        help="low-pass cut-off of the markers, zero-lag Butterworth (default %(default)s Hz, as `tlem run`; "
        "0: unfiltered)",
    )
    p.add_argument(
        "--ik-setup",
        metavar="XML",
        default=None,
        help="OpenSim IK set-up (InverseKinematicsTool .xml): its marker weights, coordinate tasks and "
        "time range (--weight and --time override it)",
    )
    p.add_argument("--weight", action="append", metavar="MARKER=W", help=WEIGHT_HELP)
    p.add_argument("--max-iterations", type=int, default=30, help="per frame (default %(default)s)")
    add_output_options(p)
    p.set_defaults(func=run)
