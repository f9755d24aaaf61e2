"""``tlem run``: the gait run, from a measured walk to muscle forces and joint contact forces."""

from __future__ import annotations

# Stage, model and output modules are imported inside run(): the command line builds every command's
# parser at start, and that should not load pinocchio, numba or matplotlib (`tlem --help`).
import argparse
import shlex
import time
from pathlib import Path

from tlem.commands.options import (
    WEIGHT_HELP,
    add_output_options,
    add_plots_option,
    invoked_as,
    marker_weights,
    output_folder,
)
from tlem.errors import TlemError
from tlem.output.plotting import PLOTS
from tlem.pipeline.settings import CRITERIA, STRENGTHS, TENDON_SLACK_LENGTHS, TENDONS, RunSettings
from tlem.pipeline.time_window import TIME_HELP, parse_time_window
from tlem.stages.plausibility import CYCLE_PEAKS, CYCLE_PEAKS_PREDICTED, predicted_anywhere


def add_run_options(parser) -> None:
    d = RunSettings()
    parser.add_argument(
        "--criterion",
        choices=CRITERIA,
        default=d.criterion,
        help="load-sharing criterion (default %(default)s: thesis ch. 5, Praagman et al. 2006)",
    )
    parser.add_argument(
        "--bounds",
        choices=("ifdo", "ido"),
        default=d.bounds,
        help="force bounds: ifdo (activation dynamics, default) or ido (static Hill bounds)",
    )
    parser.add_argument(
        "--sigma",
        type=float,
        default=d.sigma_n_cm2,
        help="specific tension N/cm² (default %(default)s: thesis ch. 5.2.4, the gait load sharing; "
        "`tlem strength` uses 27, ch. 4.2.2)",
    )
    parser.add_argument("--time", metavar="START:STOP", help=f"analyse only this time window, {TIME_HELP}")
    parser.add_argument("--weight", action="append", metavar="MARKER=W", help=WEIGHT_HELP)
    parser.add_argument(
        "--tendon-slack-lengths",
        choices=TENDON_SLACK_LENGTHS,
        default=d.tendon_slack_lengths,
        help="calibrated to the paths (default: AnyBody's TLEM calibration postures, "
        "docs/validation/tendon_calibration.md) or TLEM 2.0's Table A7 values",
    )
    parser.add_argument(
        "--tendon",
        choices=TENDONS,
        default=d.tendon,
        help="rigid tendons (default, the thesis's) or compliant ones (Thelen 2003, 3.3 %% strain at "
        "F_max) where tendon slack length >= optimal fibre length (docs/decisions.md)",
    )
    parser.add_argument(
        "--strength",
        choices=STRENGTHS,
        default=d.strength,
        help="muscle PCSA: the TLEM 2.0 specimen's scaled by mass (default) or the subject's muscle "
        "volumes from Handsfield et al. 2014 (mass x height) / fibre length (docs/decisions.md)",
    )
    parser.add_argument(
        "--hip-ligaments",
        action=argparse.BooleanOptionalAction,
        default=d.hip_ligaments,
        help=f"the hip capsule ligaments carry part of the hip moments (default {'on' if d.hip_ligaments else 'off'}; "
        "docs/decisions.md)",
    )
    ms = ",".join(f"{1000 * t:g}" for t in d.activation_time_constants_s)
    parser.add_argument(
        "--activation-time-constants",
        type=activation_time_constants,
        metavar="TAU_E,TAU_ACT,TAU_DEACT",
        default=d.activation_time_constants_s,
        help=f"IFDO's excitation, activation and deactivation time constants in ms (default {ms}; "
        "their sources and sensitivity: docs/validation/activation_dynamics.md)",
    )
    parser.add_argument(
        "--reserve-weight",
        type=float,
        default=d.reserve_weight,
        metavar="W",
        help=f"cost per N·m of the reserve actuators (default {d.reserve_weight:g}: used only where "
        "the muscles cannot balance a frame; scripts/reserve_weight.py)",
    )


def activation_time_constants(text: str) -> tuple[float, float, float]:
    """``TAU_E,TAU_ACT,TAU_DEACT`` in ms -> s (argparse type; RunSettings checks the values)."""
    parts = text.replace(" ", "").split(",")
    try:
        values = tuple(float(p) / 1000.0 for p in parts)
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(
            f"expects three times in ms, TAU_E,TAU_ACT,TAU_DEACT (e.g. 40,10,40); got {text!r}"
        )
    return values


def settings_from(args):
    return RunSettings(
        criterion=args.criterion,
        bounds=args.bounds,
        sigma_n_cm2=args.sigma,
        ik_marker_weights=marker_weights(args.weight),
        tendon_slack_lengths=args.tendon_slack_lengths,
        hip_ligaments=args.hip_ligaments,
        activation_time_constants_s=args.activation_time_constants,
        reserve_weight=args.reserve_weight,
        tendon=args.tendon,
        strength=args.strength,
    )


def emg_mapping(args):
    """``--emg CHANNEL=MUSCLE`` items as a mapping (None when there are none), parsed by the EMG stage."""
    if not getattr(args, "emg", None):
        return None
    from tlem.stages.emg import parse_mapping  # the stage module is imported only when EMG is mapped

    return parse_mapping(args.emg)


def time_window(text, option: str = "--time"):
    """(start, stop) s from ``START:STOP`` text (None when not given): :func:`tlem.pipeline.time_window.parse_time_window`,
    the one parser of time windows; ``option`` names it in errors."""
    return parse_time_window(text, option)


def in_vivo_words() -> str:
    """One line of the published walking peaks of instrumented hips and knees (tlem.analyses.in_vivo_loads)."""
    from tlem.analyses.in_vivo_loads import REFERENCE_JOINTS, reference_band, references  # not at parser build

    parts = []
    for joint in REFERENCE_JOINTS:
        lo, hi = reference_band(joint)
        means = ", ".join(f"{r.label} {r.peak_bw:.0f}" for r in references(joint) if r.peak_bw is not None)
        parts.append(f"{joint} {lo:.0f}–{hi:.0f} %BW ({means})")
    return "in vivo walking peaks: " + "; ".join(parts) + "; docs/validation/in_vivo_loads.md"


# a contact-force peak's words, the verdict's (tlem.stages.plausibility.CYCLE_PEAKS): see peak_words
PEAK_WORDS = CYCLE_PEAKS
PEAK_WORDS_PREDICTED = CYCLE_PEAKS_PREDICTED


def predicted_somewhere(summary: dict) -> bool:
    """Whether the run predicted a foot's ground reaction in any frame (``summary["ground_reactions"]``)."""
    return predicted_anywhere(summary.get("ground_reactions") or {})


def peak_words(summary: dict) -> str:
    """:data:`PEAK_WORDS`, or :data:`PEAK_WORDS_PREDICTED` for a run that predicted ground reactions."""
    return PEAK_WORDS_PREDICTED if predicted_somewhere(summary) else PEAK_WORDS


def mass_words(inputs: dict) -> str:
    """The run's body mass and where it came from (``summary["inputs"]``), one line."""
    source = inputs.get("mass") or {}
    if source.get("source") == "static plates":
        lo, hi = source["range_kg"]
        notes = "".join(f"; {n}" for n in source.get("notes", []))
        return (
            f"body mass {source['kg']:.1f} kg from the static trial's plates (SD {source['sd_kg']:.2f} kg, "
            f"{lo:.1f}–{hi:.1f} kg over {source['span_s'][0]:.2f}–{source['span_s'][1]:.2f} s; "
            f"{', '.join(source['plates'])}{notes})"
        )
    return f"body mass {inputs['mass_kg']:g} kg ({source.get('source', 'given')})"


def subject_words(scaling: dict) -> str:
    """What the scaling chose (``summary["scaling"]``): the marker set, the stature and the static frames, one line."""
    chosen = scaling.get("markerset_chosen")
    frames = str(scaling.get("static_frames", "")).split(":")[0]
    return (
        f"scaled with marker set {scaling.get('markerset')} ({chosen or 'given'}); stature {scaling['height_m']:.2f} m "
        f"({scaling.get('height_source', 'given')}); static frames: {frames} ({scaling.get('static_trial')})"
    )


def print_summary(results, out: Path, wall_s: float | None = None, plots: str | None = None) -> None:
    """The terminal's summary of a run; ``wall_s``: the command's own time, reading and writing included;
    ``plots``: the --plots chosen (:data:`tlem.output.plotting.PLOTS`), said on the last line."""
    s = results.summary
    t = s["timing"]
    took = (
        f"{wall_s:.1f} s in all ({t['total']['seconds']:.1f} s in the run's stages, reading and scaling among them; "
        "the rest start-up and writing)"
        if wall_s is not None
        else f"{t['total']['seconds']:.1f} s of computing"
    )
    print(
        f"tlem run: {s['trial']['frames']} frames ({s['trial']['start_s']:.2f}-{s['trial']['end_s']:.2f} s), "
        f"{s['settings']['criterion']} criterion, {s['settings']['bounds'].upper()} bounds, {took}"
    )
    for stage in ("inverse_kinematics", "inverse_dynamics", "muscle_paths", "load_sharing", "contact_forces"):
        if stage in t:
            print(f"  {stage:20s} {t[stage]['frames_per_second']:9.1f} frames/s")
    print(f"  {mass_words(s['inputs'])}")
    if s.get("scaling"):  # what the scaling chose (docs/guide/own_trial.md): none with --coordinates
        print(f"  {subject_words(s['scaling'])}")
    ground = s.get("ground_reactions", {})
    if ground.get("grf") == "auto":
        print("  " + auto_words(ground, s["trial"]["frames"]))
    if ground.get("source", "").startswith("predicted"):
        compared = "; ".join(
            f"{row['side']} {row['start_s']:.2f}-{row['end_s']:.2f} s r {row['vertical_r']:.2f} RMS "
            f"{row['vertical_rms_bw']:.1f} %BW"
            for row in ground.get("against_plates", [])
            if row["complete"] and row["vertical_r"] is not None
        )
        print(
            f"  ground reactions predicted from the motion (contact actuators under the feet; floor at "
            f"y = {ground['floor_y_m'] * 100:.1f} cm, its surface at {ground['floor_velocity_m_s'][0]:.2f} m/s along x)"
            + (f"; vertical against the plates per complete stance: {compared}" if compared else "")
        )
    reserve_frames = s["reserves"]["frames_with_reserve_over_1Nm"]
    at_edges = s["reserves"].get("frames_with_reserve_over_1Nm_at_recording_edges", 0)
    edge_words = (
        f", {at_edges} of them within {s['reserves']['recording_edge_s']:.2f} s of the recording's ends, where "
        f"the filters' edges make the moments unreliable"
        if at_edges
        else ""
    )
    print(
        f"  reserves above 1 N·m in {reserve_frames} of {s['trial']['frames']} frames{edge_words} "
        f"(listed in summary.json); equilibrium check {s['equilibrium_check_max_Nm']:.1e} N·m"
    )
    components = s.get("feasibility", {}).get("components", {})
    if any(c["infeasible_frames"] for c in components.values()):
        flagged = ", ".join(f"{label} {c['infeasible_frames']}" for label, c in components.items())
        without = s.get("peak_contact_force_bw_without_infeasible_frames", {})
        peaks = "; ".join(f"{joint} " + ", ".join(f"{p:.0f}" for p in v) for joint, v in without.items() if v)
        print(
            f"  frames the muscles cannot balance within their bounds (an LP; shaded in the plots): {flagged}"
            + (f"; peaks {peak_words(s)} without them: {peaks} %BW" if peaks else "")
        )
    for w in s["warnings"]:
        print(f"  warning: {w}")
    verdict = s.get("verdict")
    for line in (verdict or {}).get("lines", []):  # the last lines before the peaks: read before any number
        print(f"  {line}")
    legs = (verdict or {}).get("legs", {})
    for joint, peaks in s["peak_contact_force_bw"].items():
        name, _, side = joint.rpartition("_")
        flagged = not legs.get(side, {}).get(name, {}).get("physiological", True)
        if peaks:
            text = ", ".join(f"{p:.0f}" for p in peaks) + f" %BW {peak_words(s)}"
        else:
            stances = [x["peak_bw"] for x in s["peak_contact_force_bw_per_stance"][joint]]
            frames = f"{s['trial']['start_s']:.2f}-{s['trial']['end_s']:.2f} s"
            carried = "ground reactions in all its stance" if predicted_somewhere(s) else "its stance on the plates"
            why = f"no complete gait cycle (strike to strike, {carried}) inside {frames}"
            text = (
                (f"{why}; per stance " + ", ".join(f"{p:.0f}" for p in stances) + " %BW")
                if stances
                else f"{why}, and no stance"
            )
        print(f"  peak {joint:7s} contact force: {text}" + (" — not physiological (verdict above)" if flagged else ""))
    print(f"  ({in_vivo_words()})")
    if plots is not None:
        print(f"  plots: {plots} ({PLOTS[plots]}; --plots all|summary|none, summary.json 'plots')")
    print(f"wrote {out}/ — look at it with: {shlex.join([invoked_as(), 'view', str(out)])}")  # pasted as it is


def run(args) -> int:
    from tlem.output.gait import write_results
    from tlem.pipeline.gait import run_gait

    started = time.perf_counter()
    trial = Path(args.trial)
    if not trial.exists():
        raise TlemError("no such file", trial)
    if getattr(args, "coordinates_model", None) and not args.coordinates:
        raise TlemError("--coordinates-model names the model of a --coordinates file: give the file too, or neither")
    out = Path(args.out)
    window, static_window = time_window(args.time), time_window(args.static_time, "--static-time")  # before reading
    output_folder(
        args,
        trial,
        args.static,
        None if args.grf in ("predict", "auto", "plates") else args.grf,
        args.coordinates,
        args.markerset,
        getattr(args, "ik_setup", None),
    )  # before the computation
    # only when given: the defaults of run_gait stay as they are
    extra = {k: getattr(args, k, None) for k in ("ik_setup", "coordinates_model") if getattr(args, k, None) is not None}
    results = run_gait(
        trial,
        static=args.static,
        mass=args.mass,
        height=args.height,
        markerset=args.markerset,
        coordinates=args.coordinates,
        grf=args.grf,
        settings=settings_from(args),
        time_range=window,
        static_time=static_window,
        **extra,
        emg=emg_mapping(args),
    )
    write_results(results, out, plots=args.plots)
    print_summary(results, out, time.perf_counter() - started, plots=args.plots)
    return 0


def auto_words(ground: dict, frames: int) -> str:
    """The terminal's line on ``--grf auto`` (the default): which feet and frames were predicted."""
    if not ground.get("source", "").startswith("measured (plates) where"):
        return "ground reactions: the plates carry every stance in the analysed window (--grf auto: the plates)"
    counts = {s_: sum(v) for s_, v in ground["predicted_frames"].items()}
    if all(c == frames for c in counts.values()):
        return (
            "ground reactions: no plate carries a foot in the analysed window (a .trc trial's plates are read from "
            "its <name>_grf.mot beside it, or --grf FILE), so --grf auto (the default) predicts them from the motion "
            "in every frame (ground_reactions.mot, summary.json)"
        )
    off = ground.get("unmeasured_stance_frames", {})
    return (
        f"ground reactions: a foot stands off the plates (right {off.get('r', 0)}, left {off.get('l', 0)} "
        f"frames), so --grf auto (the default) predicts them from the motion over those contacts "
        f"(right {counts.get('r', 0)}, left {counts.get('l', 0)} of {frames} frames; the rest measured; "
        f"ground_reactions.mot, summary.json; the complete cycles below count the predicted stances too); "
        f"--grf plates for the plates alone"
    )


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "run",
        description="The gait run on one trial: scaling to the static trial, inverse kinematics, inverse dynamics, load sharing (thesis ch. 5) and joint contact forces, with plausibility checks; OpenSim .sto/.mot tables, summary.json, plots and the viewer file.",
        help="the gait run: angles, moments, muscle forces, joint contact forces",
    )
    parser.add_argument(
        "trial", metavar="TRIAL", help="walking trial: .c3d, .trc (with its _grf.mot/.xml beside it) or .csv"
    )
    parser.add_argument(
        "--static", metavar="STATIC", help="static trial for scaling (default: the trial's first frames)"
    )
    parser.add_argument(
        "--static-time",
        metavar="START:STOP",
        help=f"the static frames, {TIME_HELP} (default: frames where every scale marker is present "
        "and the subject stands stillest)",
    )
    parser.add_argument(
        "--mass",
        type=float,
        help="body mass in kg (default: from the trial, if it has one, else "
        "weighed by the static trial's force plates when both feet stand on them)",
    )
    parser.add_argument("--height", type=float, help="stature in m (default: estimated from the leg lengths)")
    parser.add_argument("--markerset", help="marker set name or TOML file (default: the best-matching shipped set)")
    parser.add_argument(
        "--coordinates",
        metavar="MOT",
        help="use these coordinates instead of IK (.mot: tlem's, or OpenSim gait2392/gait2354, Hamner 2010 "
        "or Rajagopal 2015 coordinates, recognised from the columns and converted to tlem's signs)",
    )
    parser.add_argument(
        "--coordinates-model",
        metavar="NAME",
        help="the model of --coordinates: tlem, gait2392, gait2354, hamner2010, rajagopal2015 "
        "(default: recognised from the file)",
    )
    parser.add_argument(
        "--ik-setup",
        metavar="XML",
        help="OpenSim IK set-up (InverseKinematicsTool .xml): marker weights, coordinate tasks, time range "
        "(--weight and --time override it)",
    )
    parser.add_argument(
        "--grf",
        metavar="FILE|auto|plates|predict",
        help="a .trc trial's ground reactions (.mot, or an ExternalLoads .xml naming one) if not beside it; "
        "refused for a .c3d or .csv trial, which carries its own; 'auto' (default): the plates where they "
        "carry a foot, predicted from the motion where a foot stands off them (contact actuators "
        "under the feet in the load sharing); 'plates': the plates alone; 'predict': predicted in "
        "every frame (the trial's plates only compared)",
    )
    add_run_options(parser)
    parser.add_argument(
        "--emg",
        action="append",
        metavar="CHANNEL=MUSCLE",
        help="map an EMG channel of the trial to a model muscle, e.g. RVAS=vastus_lateralis_r "
        "(beside the shipped label table); repeatable",
    )
    parser.add_argument("--out", required=True, help="output folder (written atomically)")
    add_output_options(parser)
    add_plots_option(parser)
    parser.set_defaults(func=run)
