"""``tlem strength``: maximal isometric joint moments over a joint's range (thesis ch. 4)."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
from pathlib import Path

from tlem.commands.options import add_output_options, output_folder, positive_number
from tlem.errors import TlemError

RIGHT_AXES = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r", "subtalar_angle_r")


def parse_lengthening(text: str | None) -> dict[str, float]:
    out = {"patellar": 0.0, "achilles": 0.0}
    if not text:
        return out
    for item in text.split(","):
        name, _, value = item.partition("=")
        name = name.strip()
        if name not in out:
            raise TlemError(f"--tendon-lengthening knows 'patellar' and 'achilles', got {name!r}")
        try:
            out[name] = float(value)
        except ValueError:
            raise TlemError(f"--tendon-lengthening expects NAME=METRES, got {item!r}") from None
    return out


def lengthening_words(lengthening: dict[str, float]) -> str:
    """``{"patellar": 0.05, "achilles": 0.0}`` in words for a title."""
    given = [f"{name} tendon +{value * 100:g} cm" for name, value in lengthening.items() if value]
    return ", ".join(given) if given else "no tendon lengthening"


def headline(curve) -> str:
    """One line per coordinate: the active peaks and their angles (the passive elements' force, which
    grows without bound at the end of the range, is not the muscles' strength); passive named where it
    makes the total over twice the active peak (a flag for the eye, not a physiological limit)."""
    from tlem.analyses.strength import direction_words  # inside: the module loads muscles/pinocchio (see the top)

    lab = direction_words(curve.coordinate)
    parts = []
    for d, word in (("pos", lab[0]), ("neg", lab[1])):
        value, angle = curve.peak(f"{d}_active")
        text = f"{word} {value:6.1f} N·m at {angle:5.0f}°"
        total, at = curve.peak(f"{d}_total")
        if total > 2.0 * max(value, 1e-9):
            text += f" (with passive {total:.0f} N·m at {at:.0f}°: over twice the active peak, the uncapped passive element)"
        parts.append(text)
    return f"{curve.coordinate:18s} " + ", ".join(parts)


def run(args) -> int:
    from rich.progress import track

    import tlem
    from tlem.analyses.moment_arms import check_coordinate, parse_at
    from tlem.analyses.strength import joint_range_deg, strength_curve
    from tlem.output.strength import write_strength

    out = Path(args.out)
    if not out.parent.exists():
        raise TlemError("the parent folder does not exist", out.parent)
    output_folder(args)  # before the computation
    lengthening = parse_lengthening(args.tendon_lengthening)
    at = parse_at(args.at)
    model = tlem.load_model(mass=args.mass, height=args.height)
    coordinates = [args.coordinate] if args.coordinate else list(RIGHT_AXES)
    for c in coordinates:
        check_coordinate(model, c)
    curves = []
    for c in track(coordinates, description="strength curves", transient=True):
        angles = joint_range_deg(model, c, args.step)
        curves.append(
            strength_curve(
                model,
                c,
                angles,
                at,
                args.sigma,
                lengthening["patellar"],
                lengthening["achilles"],
                contributions_at=args.contributions,
            )
        )
    settings = {
        "sigma_n_cm2": args.sigma,
        "tendon_lengthening_m": lengthening,
        "at_deg": at,
        "step_deg": args.step,
        "mass_kg": model.mass,
        "height_m": model.height,
        "postures_deg": {c.coordinate: c.posture_deg for c in curves},
        "peaks": {
            c.coordinate: {
                d: dict(zip(("moment_Nm", "angle_deg"), c.peak(d), strict=False))
                for d in ("pos_active", "pos_total", "neg_active", "neg_total")
            }
            for c in curves
        },
        "tlem_version": tlem.__version__,
    }
    write_strength(
        out,
        curves,
        settings,
        args.contributions,
        f"maximal isometric moments, σ {args.sigma:g} N/cm², {lengthening_words(lengthening)}",
    )
    print("active peaks (contractile force at full activation; passive forces apart, in the CSV files):")
    for c in curves:
        print(headline(c))
    print(f"wrote {out}/ (CSV per coordinate, strength.png, strength.json)")
    return 0


def register(subparsers) -> None:
    from tlem.model.defaults import DEFAULT_HEIGHT_M, DEFAULT_MASS_KG
    from tlem.model.defaults import DEFAULT_STRENGTH_SIGMA_N_CM2 as DEFAULT_SIGMA_N_CM2

    parser = subparsers.add_parser(
        "strength",
        help="maximal isometric joint moments over a joint's range (thesis ch. 4)",
        description="Maximal isometric joint moments over a joint's range of motion at full "
        "activation (thesis ch. 4 eq. 9-10): the active (contractile) and the "
        "passive moment of every element with a moment arm, per direction.",
    )
    parser.add_argument("--coordinate", help="one coordinate, e.g. knee_angle_r (default: the six right-leg axes)")
    parser.add_argument(
        "--sigma",
        type=positive_number("N/cm²"),
        default=DEFAULT_SIGMA_N_CM2,
        help="specific tension in N/cm² (default %(default)s: thesis ch. 4.2.2, the value its maximal isometric "
        "moments were compared with; `tlem run` uses 45 N/cm², thesis ch. 5.2.4, the value of the gait "
        "load sharing)",
    )
    parser.add_argument(
        "--tendon-lengthening",
        metavar="patellar=M,achilles=M",
        help="lengthen the patellar and/or Achilles tendon (m), e.g. patellar=0.05,achilles=0.05 (thesis ch. 4.3)",
    )
    parser.add_argument(
        "--at",
        action="append",
        metavar="COORD=DEG",
        help="posture of another joint (default: thesis ch. 4 Figure 2 conditions); repeatable",
    )
    parser.add_argument(
        "--step", type=positive_number("degrees"), default=2.0, help="angle step in degrees (default %(default)s)"
    )
    parser.add_argument(
        "--contributions", type=float, metavar="DEG", help="also write each element's share at this angle"
    )
    parser.add_argument("--mass", type=float, default=DEFAULT_MASS_KG, help="body mass in kg (default %(default)s)")
    parser.add_argument("--height", type=float, default=DEFAULT_HEIGHT_M, help="stature in m (default %(default)s)")
    parser.add_argument("--out", required=True, help="output folder (replaced atomically)")
    add_output_options(parser)
    parser.set_defaults(func=run)
