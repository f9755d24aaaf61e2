"""``tlem batch``: a session's trials on Dask (a LocalCluster, or an existing scheduler), resumable."""

from __future__ import annotations

# The batch module (dask, the pipeline) is imported inside run(): the command line builds every
# command's parser at start, and that should not load dask, pinocchio or numba (`tlem --help`).
from pathlib import Path

from tlem.commands.options import BATCH_FORCE_HELP, add_output_options, add_plots_option
from tlem.errors import TlemError
from tlem.output.plotting import DEFAULT_BATCH_PLOTS


def run(args) -> int:
    from tlem.pipeline.cluster import start_worker_server

    session = Path(args.session)
    if session.is_dir():
        raise TlemError(
            "a folder, not a session file (a .toml or .csv listing the trials; see `tlem batch --help`)", session
        )
    if not session.is_file():
        raise TlemError("no such session file", session)
    if args.workers is not None and args.workers < 1:
        raise TlemError(f"--workers must be at least 1, got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise TlemError("--workers sizes the local cluster; with --scheduler the cluster has its own workers")
    if args.scheduler is None:  # a local cluster: its workers' imports start now, beside this process's
        start_worker_server()
    from tlem.pipeline.batch import run_batch

    report = run_batch(
        session, args.out, workers=args.workers, scheduler=args.scheduler, force=args.force, plots=args.plots
    )
    return 1 if (report["status"] == "failed").any() else 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "batch",
        description="Run every trial of a session file (CSV or TOML) as `tlem run` does, on dask.distributed (a local cluster, or --scheduler); a trial whose result exists with the same inputs is skipped, a failing trial is reported and the others go on; writes a batch report and cohort tables and plots.",
        help="run a session's trials on Dask (resumable), with a batch report and cohort tables",
    )
    parser.add_argument(
        "session",
        metavar="SESSION",
        help="session file (.toml or .csv): trial, static, mass, height, markerset, time, ... per trial",
    )
    parser.add_argument("--out", required=True, help="batch folder: one result folder per trial, the report, cohort/")
    parser.add_argument("--workers", type=int, help="local worker processes, one thread each (default: CPU count)")
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://10.0.0.5:8786, instead of a local cluster",
    )
    add_output_options(parser, force_help=BATCH_FORCE_HELP)
    add_plots_option(
        parser,
        default=DEFAULT_BATCH_PLOTS,
        about="; a batch draws no per-trial figure unless asked (its cohort plots are drawn in every case)",
    )
    parser.set_defaults(func=run)
