"""``tlem scale``: scale TLEM 2.0 to a subject from a static trial (see :mod:`tlem.stages.calibration`)."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
import argparse
from pathlib import Path

import numpy as np

from tlem.commands.options import add_output_options, output_folder, positive_number
from tlem.errors import TlemError
from tlem.pipeline.settings import RunSettings
from tlem.pipeline.time_window import TIME_HELP, deprecated_form, parse_time_window


def static_window(values) -> tuple[float, float] | None:
    """``--time START:STOP`` in s (:func:`tlem.pipeline.time_window.parse_time_window`, the form of every command);
    the old ``--time START STOP`` is still taken for one release, with a note on stderr."""
    if not values:
        return None
    if len(values) == 2:
        deprecated_form("`tlem scale --time START STOP`", "--time START:STOP")
        return parse_time_window(":".join(values))
    return parse_time_window(" ".join(values))


def run(args) -> int:
    from rich.console import Console

    from tlem.io.prepare import prepare
    from tlem.io.read import read_trial
    from tlem.model.load import check_body
    from tlem.output.calibration import report_markdown, save_scaled
    from tlem.stages.body_mass import mass_from_plates
    from tlem.stages.calibration import scale_model

    console = Console()
    time_range = static_window(args.time)  # before anything is read
    output_folder(args, args.static, args.markerset)  # before the computation
    if args.first_frames < 1:
        raise TlemError(
            f"--first-frames must be at least 1 (the frames a walking trial is scaled on), not {args.first_frames}"
        )
    if not (np.isfinite(args.marker_cutoff) and args.marker_cutoff >= 0):
        raise TlemError(f"--marker-cutoff must be a frequency >= 0 Hz (0: no filter), not {args.marker_cutoff:g}")
    raw = read_trial(args.static)
    mass = args.mass
    if mass is None:
        mass = raw.subject.get("mass_kg")
        if mass is None:  # weighed by its plates (tlem.stages.body_mass), or an error asking for --mass
            weighed = mass_from_plates(raw, time_range=time_range, cutoff_hz=RunSettings.force_cutoff_hz)
            mass = weighed.mass_kg
            lo, hi = weighed.range_kg
            console.print(
                f"body mass {mass:.1f} kg from the static trial's plates (SD {weighed.sd_kg:.2f} kg, "
                f"{lo:.1f}–{hi:.1f} kg; {', '.join(weighed.plates)})"
            )
            for note in weighed.notes:
                console.print(f"note: {note}")
        check_body(mass, None, raw.path)
    trial = prepare(raw, cutoff={"markers": args.marker_cutoff or None, "forces": RunSettings.force_cutoff_hz})
    scaled = scale_model(
        trial,
        mass,
        args.height,
        args.markerset,
        time_range=time_range,
        first_frames=args.first_frames,
        specimen_mass=args.specimen_mass,
        register_landmarks=not args.keep_landmarks,
        foot_flat=args.foot_flat,
    )
    out = save_scaled(scaled, Path(args.out))
    r = scaled.report
    console.print(
        f"marker set [bold]{r['markerset']}[/bold] ({r['markerset_chosen']}); static frames: {r['static_frames']}"
    )
    for seg, f in r["factors"].items():
        console.print(f"  {seg:8s} x {f[0]:.3f}  y {f[1]:.3f}  z {f[2]:.3f}")
    console.print(
        f"static residual: landmark markers on the scaled landmarks RMS {r['static_residual_landmarks_rms_mm']:.1f} mm; "
        f"all markers after registration RMS {r['static_residual_all_rms_mm']:.2f} mm"
    )
    if r["markers_unknown"]:
        console.print(f"markers not in the set (not used): {', '.join(r['markers_unknown'])}")
    for note in r["notes"]:
        console.print(f"note: {note}")
    written = ", ".join(
        sorted(p.name + ("/" if p.is_dir() else "") for p in Path(out).iterdir() if not p.name.startswith("."))
    )
    console.print(f"wrote {out} ({written})")
    if args.verbose:
        console.print(report_markdown(r))
    return 0


def register(subparsers) -> None:
    from tlem.model.defaults import SPECIMEN_MASS_KG

    p = subparsers.add_parser(
        "scale",
        help="scale the model to a subject from a static trial (markers)",
        description="Scale the TLEM model to a subject from a static trial's markers: segment "
        "factors from landmark distances, the scaled model and its marker placement "
        "written to a folder that `tlem ik`, `moment-arms --model` and `view` read.",
    )
    p.add_argument(
        "static", help="static trial (.trc, .c3d, .csv); a walking trial's first frames are used if it moves"
    )
    p.add_argument(
        "--mass",
        type=float,
        help="body mass in kg (default: from the trial, else weighed by its force plates when both feet stand on them)",
    )
    p.add_argument(
        "--height",
        type=float,
        default=None,
        help="stature in m (inertia regression); default: from the file, else estimated from the leg",
    )
    p.add_argument(
        "--markerset",
        default=None,
        help="helen-hayes, gait2392, cleveland or a TOML file; default: the shipped set that matches the trial",
    )
    p.add_argument("--out", required=True, help="folder to write the scaled model into")
    p.add_argument(
        "--time",
        nargs="+",
        metavar="START:STOP",
        help=f"the static frames, {TIME_HELP} (START STOP, the old form, is deprecated); default: the frames with every landmark "
        "marker present (all of a standing trial; of a moving one, the stretch where they move least)",
    )
    p.add_argument(
        "--first-frames",
        type=int,
        default=10,
        help="consecutive frames used when the trial is not static (default %(default)s)",
    )
    p.add_argument(
        "--specimen-mass",
        type=positive_number("kg"),
        default=SPECIMEN_MASS_KG,
        help="the specimen's body mass in kg for the muscle mass/PCSA ratios (default %(default)s)",
    )
    p.add_argument(
        "--keep-landmarks",
        action="store_true",
        help="keep landmark markers on the scaled landmarks instead of registering them from the static trial",
    )
    p.add_argument(
        "--foot-flat",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="register the foot markers with the feet flat on the floor (default: yes for a standing "
        "trial, no when the first frames of a moving trial are used)",
    )
    p.add_argument(
        "--marker-cutoff",
        type=float,
        default=RunSettings.marker_cutoff_hz,
        metavar="HZ",
        help="low-pass cut-off of the markers, zero-lag Butterworth (default %(default)s Hz, as `tlem run` "
        "filters the static trial; 0: unfiltered)",
    )
    p.add_argument("-v", "--verbose", action="store_true", help="print the whole report")
    add_output_options(p)
    p.set_defaults(func=run)
