"""``tlem check-paths``: sweep the joints and report muscle paths that jump, enter a wrapping surface or give NaN."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
import json

from tlem.commands.options import positive_number
from tlem.errors import TlemError

BONES_DEFAULTS = {"side": "r", "threshold": 3.0, "every": 1}  # the options of --bones (and --trial), their defaults


def run(args) -> int:
    given = [f"--{k}" for k in BONES_DEFAULTS if getattr(args, k) is not None]
    for k, default in BONES_DEFAULTS.items():
        setattr(args, k, default if getattr(args, k) is None else getattr(args, k))
    if args.bones or args.trial is not None:
        return run_bones(args)
    if given:  # they would be ignored: the sweep without --bones tests no bone
        raise TlemError(f"{', '.join(given)}: an option of --bones (the paths against the bone meshes); add --bones")
    args.step = 1.0 if args.step is None else args.step
    import tlem
    from tlem.analyses.moment_arms import check_paths

    model = tlem.load_model()
    result = check_paths(model, step_deg=args.step)
    if args.json:
        print(
            json.dumps(
                {
                    "ok": result.ok,
                    "sweeps": result.sweeps,
                    "configurations": result.configurations,
                    "problems": [p.__dict__ for p in result.problems],
                },
                indent=1,
            )
        )
        return 0 if result.ok else 1
    from rich.console import Console

    console = Console()
    console.print(
        f"checked {len(model.muscles.names)} elements over {result.sweeps} sweeps "
        f"({result.configurations} configurations, {args.step:g} deg steps)"
    )
    if result.ok:
        console.print("[green]no problems: no NaN, no jumps, no path inside its wrapping surface[/green]")
        return 0
    console.print(problems_table(result.problems))
    return 1


SIDES = {"r": "r", "l": "l", "both": "rl"}


def run_bones(args) -> int:
    """``--bones``: the paths against the bone meshes over a posture sweep, or over a gait result's motion."""
    from pathlib import Path

    import tlem
    from tlem.analyses import bone_clearance as bc  # inside: loads coal, pinocchio and the meshes

    if args.every < 1:
        raise TlemError(f"--every must be a positive number of frames, got {args.every}")
    sides = SIDES[args.side]
    if args.trial is not None:
        folder = Path(args.trial)
        motion = folder / "coordinates.mot"
        if not motion.is_file():
            raise TlemError("not a gait result folder: no coordinates.mot (made by `tlem run`)", folder)
        model = tlem.load_model(folder / "model") if (folder / "model").is_dir() else tlem.load_model()
        postures = bc.trial_postures(model, *trial_coordinates(model, motion), every=args.every)
        what = f"{len(postures)} frames of {motion}"
    else:
        model = tlem.load_model()
        step = 15.0 if args.step is None else args.step
        postures = bc.sweep_postures(model, step, sides)
        what = f"{len(postures)} postures ({step:g} deg steps)"
    elements = bc.side_elements(model, sides)
    meshes = bc.side_meshes(bc.bone_meshes(model), sides)
    rows = bc.summarise(
        bc.clearance(model, postures, elements=elements, threshold_m=args.threshold / 1000.0, meshes=meshes)
    )
    if args.json:
        print(
            json.dumps(
                {
                    "ok": not rows,
                    "elements": int(len(elements)),
                    "postures": len(postures),
                    "threshold_mm": args.threshold,
                    "problems": [r.__dict__ for r in rows],
                },
                indent=1,
            )
        )
        return 0 if not rows else 1
    from rich.console import Console

    console = Console()
    console.print(
        f"checked {len(elements)} elements against {len(meshes)} bone meshes over {what}; "
        f"threshold {args.threshold:g} mm"
    )
    if not rows:
        console.print("[green]no path runs through bone deeper than the threshold[/green]")
        return 0
    console.print(clearance_table(rows))
    return 1


def trial_coordinates(model, motion):
    """(coordinates (n, 21) in the model's order, time (n,)) from a result's coordinates.mot."""
    import numpy as np  # inside, as the other imports of this module: not loaded by `tlem --help`

    from tlem.io.opensim import read_table  # inside: see the note at the top

    table = read_table(motion)
    missing = [c for c in model.coordinate_names if c not in table.names]
    if missing:
        raise TlemError(f"coordinates.mot lacks the columns {', '.join(missing)}", motion)
    if table.header.get("inDegrees", "yes").lower() != "yes":
        raise TlemError("coordinates.mot must be in degrees (inDegrees=yes), as `tlem run` writes it", motion)
    values = np.column_stack([table.column(c) for c in model.coordinate_names])
    if not np.all(np.isfinite(values)):
        raise TlemError("coordinates.mot has non-numeric or missing values", motion)
    return values, table.column("time")


def clearance_table(rows):
    """Element, bone, kind, depth: the element names whole in an 80-column terminal."""
    from rich.table import Table  # inside: rich is loaded only when a table is printed

    from tlem.analyses.bone_clearance import ATTACHMENT  # inside: loaded only when a table is printed

    table = Table(
        title=f"{len(rows)} element-bone pairs deeper than the threshold (the deepest posture of each)",
        caption="mm: depth inside the bone; * a path point itself lies that deep (else the path's "
        "stretch inside, at its middle); n: postures over the threshold",
    )
    table.add_column("element", no_wrap=True, min_width=max((len(r.element) for r in rows), default=7))
    table.add_column("bone", no_wrap=True)
    table.add_column("mm", justify="right", no_wrap=True)
    table.add_column("n", justify="right", no_wrap=True)
    table.add_column("deepest at", overflow="fold")
    for r in rows:
        table.add_row(
            r.element,
            r.bone,
            f"{r.depth_mm:.1f}{'*' if r.kind == ATTACHMENT else ''}",
            str(r.postures),
            r.posture.replace(",", ", "),
        )
    return table


def problems_table(problems):
    """The problems as a rich table whose element names stay whole in an 80-column terminal (the other
    columns wrap instead of being cut)."""
    from rich.table import Table  # inside: rich is loaded only when a table is printed

    table = Table(title=f"{len(problems)} problems (first occurrence per element and kind)")
    table.add_column("element", no_wrap=True, min_width=max((len(p.element) for p in problems), default=7))
    table.add_column("problem", overflow="fold")
    table.add_column("coordinate", overflow="fold")
    table.add_column("deg", justify="right", no_wrap=True)
    table.add_column("detail", overflow="fold")
    for p in problems:
        table.add_row(p.element, p.kind, p.coordinate, f"{p.angle_deg:.0f}", p.detail)
    return table


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "check-paths",
        help="sweep every coordinate and report muscle path problems",
        description="Sweep every coordinate over its range and report muscle paths that give "
        "NaN, jump, or pass inside their wrapping surface (exit status 1 if any).",
    )
    parser.add_argument(
        "--step",
        type=positive_number("degrees"),
        default=None,
        help="sweep step in degrees, a positive number (default 1; with --bones 15)",
    )
    parser.add_argument("--json", action="store_true", help="print the problems as JSON")
    parser.add_argument(
        "--bones",
        action="store_true",
        help="test the paths against the bone meshes (coal): list elements and postures where a path "
        "runs through bone deeper than --threshold",
    )
    parser.add_argument(
        "--trial",
        metavar="RESULT_DIR",
        default=None,
        help="with --bones: the postures of a gait result folder (its coordinates.mot, and its model/ "
        "if scaled) instead of the sweep",
    )
    parser.add_argument("--every", type=int, default=None, help="with --trial: every N-th frame (default 1)")
    parser.add_argument(
        "--side",
        choices=sorted(SIDES),
        default=None,
        help="with --bones: the elements of this side (default r; the generic model is symmetric "
        "but its pelvis mesh is the specimen's)",
    )
    parser.add_argument(
        "--threshold",
        type=positive_number("mm"),
        default=None,
        help="with --bones: depth in mm below which a path is not reported (default 3.0)",
    )
    parser.set_defaults(func=run)
