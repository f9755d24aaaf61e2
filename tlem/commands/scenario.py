"""``tlem scenario``: clinical what-if scenarios (weakness, tendon transfer, lengthening; thesis ch. 6).

``tlem scenario list`` names the shipped examples; ``tlem scenario run FILE|NAME --trial ...`` runs the
baseline and every scenario of the file on one set of kinematics and moments and writes the gait-run
outputs of each plus a comparison report. Format: docs/scenarios/README.md.
"""

from __future__ import annotations

# The pipeline, analysis and output modules are imported inside run(): the command line builds every
# command's parser at start, and that must not load pinocchio, numba or matplotlib (`tlem --help` stays fast).
# The scenario file module is light (tomllib, numpy), as are the run command's option helpers.
import sys
import time as clock
from pathlib import Path

from tlem.analyses.scenario_file import load_scenarios, shipped_scenarios
from tlem.commands.options import add_output_options, output_folder, plural
from tlem.commands.run import add_run_options, peak_words, settings_from, time_window
from tlem.errors import TlemError


def list_(args) -> int:
    for name, path in shipped_scenarios().items():
        f = load_scenarios(path)
        print(f"{name:32s} {f.title}")
        for s in f.scenarios:
            print(f"  {s.name:30s} {s.label}")
    return 0


def run(args) -> int:
    from tlem.output.scenarios import write_scenario_run
    from tlem.pipeline.gait import prepare_motion
    from tlem.pipeline.scenarios import run_scenarios

    scenario_file = load_scenarios(args.file)  # validate before the slow part
    trial = Path(args.trial)
    if not trial.exists():
        raise TlemError("no such file", trial)
    if args.static is not None and not Path(args.static).exists():
        raise TlemError("no such file", args.static)
    settings = settings_from(args)
    window = time_window(args.time)  # before anything is printed or read
    output_folder(args, scenario_file.path, trial, args.static, args.markerset)  # before the computation
    import tlem
    from tlem.analyses.scenarios import apply_scenario  # the scenarios' check, before the motion is prepared

    generic = tlem.load_model()  # the subject's model has the same names: a wrong one stops here, in a second
    for scenario in scenario_file.scenarios:
        apply_scenario(generic, scenario, settings, scenario_file.path)
    started = clock.perf_counter()
    print(
        f"tlem scenario: {scenario_file.title} ({plural(len(scenario_file.scenarios), 'scenario')} + baseline)",
        flush=True,
    )
    print("preparing the motion (scaling, inverse kinematics, inverse dynamics)", flush=True)
    motion = prepare_motion(
        trial,
        static=args.static,
        mass=args.mass,
        height=args.height,
        markerset=args.markerset,
        settings=settings,
        time_range=window,
        ground=args.grf,
    )
    run_ = run_scenarios(
        motion, scenario_file, settings, progress=lambda text: print(text, flush=True), ground=args.grf
    )
    out = write_scenario_run(run_, Path(args.out), gait_outputs=not args.no_gait_outputs)
    m = run_.metrics
    for name in ("baseline", *run_.results):
        hip = m[name]["contact"]
        angles = hip["hip_r"]["angles_stance_deg"]["frontal"]
        print(
            f"  {name:28s} hip peak r/l {_per_cycle(hip['hip_r'])}/{_per_cycle(hip['hip_l'])} %BW {peak_words(run_.baseline.summary)} "
            f"(maximum over the window {hip['hip_r']['peak_bw']:.0f}/{hip['hip_l']['peak_bw']:.0f}), "
            f"hip r frontal angle {angles['mean']:.1f} ± {angles['sd']:.1f} deg, "
            f"reserves in {m[name]['reserves_total_frames']}/{m[name]['frames']} frames"
            + _verdict_words(run_.baseline if name == "baseline" else run_.results[name])
        )
    for warning in run_.baseline.summary.get("warnings", []):  # the trial's: every run shares its motion
        print(f"  warning: {warning}")
    print(f"wrote {out}/report.md ({clock.perf_counter() - started:.1f} s)")
    return 0


def _verdict_words(results) -> str:
    """A run's verdict (summary.json ``verdict``) at the end of its line: empty where the loads pass it."""
    verdict = results.summary.get("verdict") or {}
    flagged = verdict.get("not_physiological") or []
    return f"; NOT physiological: {', '.join(flagged)} (its summary.json verdict)" if flagged else ""


def _per_cycle(contact: dict) -> str:
    """The highest peak per complete gait cycle on the plates of one joint and side, or "–" without a cycle."""
    cycles = contact.get("peak_per_cycle_bw") or []
    return f"{max(cycles):.0f}" if cycles else "–"


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "scenario",
        help="what-if scenarios: muscle weakness, tendon transfer, lengthening",
        description="What-if scenarios on one trial (thesis ch. 6): muscle weakness, tendon "
        "transfer, tendon lengthening, from a scenario file (.toml). `tlem "
        "scenario list` names the shipped files; `tlem scenario run FILE --trial "
        "TRIAL --out DIR` solves the baseline and each scenario on the trial's "
        "kinematics and moments and compares them.",
    )
    sub = parser.add_subparsers(dest="scenario_command", metavar="ACTION")
    p_list = sub.add_parser(
        "list",
        description="The scenario files shipped with tlem (tlem/data/scenarios), with their titles.",
        help="the shipped example scenario files",
    )
    p_list.set_defaults(func=list_)
    p_run = sub.add_parser(
        "run",
        description="Solve the load sharing for the baseline and for every scenario of a file on one trial's kinematics and moments (thesis ch. 6), and compare contact forces, muscle forces, reserves and strength.",
        help="run the baseline and the scenarios of a file on one trial",
    )
    p_run.add_argument("file", metavar="FILE", help="scenario file (.toml) or the name of a shipped example")
    p_run.add_argument("--trial", required=True, help="walking trial: .c3d, .trc (with its _grf.mot beside it) or .csv")
    p_run.add_argument(
        "--static", metavar="STATIC", help="static trial for scaling (default: the trial's first frames)"
    )
    p_run.add_argument(
        "--mass",
        type=float,
        help="body mass in kg (default: from the trial, if it has one, else "
        "weighed by the static trial's force plates when both feet stand on them)",
    )
    p_run.add_argument("--height", type=float, help="stature in m (default: estimated from the leg lengths)")
    p_run.add_argument("--markerset", help="marker set name or TOML file (default: the best-matching shipped set)")
    p_run.add_argument(
        "--grf",
        choices=("auto", "plates", "predict"),
        default="auto",
        help="the baseline's ground reactions, as tlem run's --grf: 'auto' (default) the plates where they carry a "
        "foot, predicted from the motion where it stands off them; 'plates'; 'predict' in every frame. Every "
        "scenario shares the baseline's reactions, so that the joint moments stay the same",
    )
    add_run_options(p_run)
    p_run.add_argument(
        "--no-gait-outputs", action="store_true", help="write only the comparison, not each run's gait-run folder"
    )
    p_run.add_argument("--out", required=True, help="output folder (written atomically)")
    add_output_options(p_run)
    p_run.set_defaults(func=run)

    def no_action(args):
        parser.print_help(sys.stderr)
        return 2

    parser.set_defaults(func=no_action)
