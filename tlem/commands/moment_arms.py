"""``tlem moment-arms``: moment-arm curves of a muscle's elements about one coordinate (CSV, PNG)."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
from pathlib import Path

from tlem.commands.options import add_file_output_options, output_file
from tlem.errors import TlemError


def run(args) -> int:
    import tlem
    from tlem.analyses.moment_arms import moment_arm_curve, parse_at, parse_range
    from tlem.output.moment_arms import plot_moment_arms, write_moment_arm_csv

    out = Path(args.out)
    if not out.parent.exists():
        raise TlemError("the output folder does not exist", out.parent)
    plot = Path(args.plot) if args.plot else None
    if plot is not None and plot.suffix.lower() != ".png":  # matplotlib would write PNG bytes into a .jpg
        raise TlemError("the plot is written as PNG: give a file name ending in .png", plot)
    if plot is not None and not plot.parent.exists():
        raise TlemError("the plot's folder does not exist", plot.parent)
    output_file(args, out)  # before the computation: never over a file tlem did not write
    if plot is not None:
        output_file(args, plot, "--plot")
    if args.model is not None and not Path(args.model).exists():
        raise TlemError("no such model folder (a `tlem scale` or `tlem run` output's model/)", Path(args.model))
    model = tlem.load_model(args.model)
    angles = parse_range(args.range)
    at = parse_at(args.at)
    names, curves = moment_arm_curve(model, args.muscle, args.coordinate, angles, at)
    write_moment_arm_csv(out, angles, names, curves, args.muscle, args.coordinate, at, model)
    print(f"wrote {out} ({len(names)} elements x {len(angles)} angles)")
    if plot is not None:
        plot_moment_arms(plot, angles, names, curves, args.muscle, args.coordinate, at)
        print(f"wrote {plot}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "moment-arms",
        help="moment-arm curves of a muscle about one coordinate",
        description="Moment arms (r = -dL/dq) of every element of a muscle about one "
        "coordinate over a range of angles, as CSV and optionally a plot; of the "
        "generic model, or of a scaled one (--model).",
    )
    parser.add_argument(
        "--model",
        metavar="DIR",
        help="a scaled model: a `tlem scale` folder or a `tlem run` result's model/ (default: generic)",
    )
    parser.add_argument("--muscle", required=True, help="an element, part or group, e.g. gluteus_medius_r")
    parser.add_argument("--coordinate", required=True, help="e.g. hip_flexion_r")
    parser.add_argument("--range", required=True, help="START:STOP[:STEP] in degrees, e.g. -10:120:5")
    parser.add_argument("--at", action="append", metavar="COORD=DEG", help="fix another coordinate; repeatable")
    parser.add_argument("--out", required=True, help="CSV file to write")
    parser.add_argument("--plot", help="PNG file to write with every element's curve")
    add_file_output_options(parser)
    parser.set_defaults(func=run)
