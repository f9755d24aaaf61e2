"""Command-line values shared by several commands (parsed into plain data, with clear errors)."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

import numpy as np

from tlem.errors import TlemError
from tlem.output.folders import prepare_output, prepare_output_file, replacing
from tlem.output.plotting import DEFAULT_PLOTS, PLOTS


def marker_weights(items) -> dict[str, float]:
    """``["R.Heel=2", "L.Toe.Med=0"]`` (repeated ``--weight NAME=W``) -> ``{"R.Heel": 2.0, ...}``."""
    out = {}
    for item in items or []:
        name, sep, value = item.rpartition("=")
        try:
            weight = float(value)
        except ValueError:
            weight = np.nan
        if not sep or not name or not (np.isfinite(weight) and weight >= 0):
            raise TlemError(f"--weight expects MARKER=W with W a number >= 0 (0 leaves the marker out), got {item!r}")
        out[name] = weight
    return out


def positive_number(units: str) -> Callable[[str], float]:
    """An argparse ``type``: a positive finite number in ``units`` (a sweep's step, a tension, a depth). 0, a negative
    number, nan or inf is the option's one-line error, exit status 2, before any computation (a step of 0 gave numpy's
    "Maximum allowed size exceeded" traceback, a negative one swept nothing and reported no problems)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be a positive finite number of {units}, got {text!r}")
        return value

    return parse


def plural(count: int, word: str, many: str | None = None) -> str:
    """``1 scenario``, ``2 scenarios`` (``many``: an irregular plural)."""
    return f"{count} {word if count == 1 else (many or word + 's')}"


def invoked_as() -> str:
    """The command as the user typed it, for the hints tlem prints (``look at it with: tlem view ...``): ``tlem``
    when that is the one on the PATH, else the path typed (``.venv/bin/tlem`` after the README's set-up without
    activating the venv)."""
    import os
    import shutil
    import sys

    typed = sys.argv[0] if sys.argv else "tlem"
    if os.path.basename(typed) != "tlem":  # python -m tlem, or a test calling main()
        return "tlem"
    on_path = shutil.which("tlem")
    if on_path and os.path.realpath(on_path) == os.path.realpath(typed):
        return "tlem"
    return typed


WEIGHT_HELP = (
    "set a marker's inverse-kinematics weight, e.g. --weight R.Heel=2 (default: the marker set's, 1 for "
    "most markers); 0 leaves the marker out; repeatable"
)


FORCE_HELP = (
    "replace the --out folder even if it is not a tlem result, holds files its run did not write, or is a "
    "`tlem batch` folder (everything in it is deleted; a folder holding an input of the run is still refused)"
)
BATCH_FORCE_HELP = (
    "replace the --out folder even if it is not a batch folder (a folder that is not a tlem result, another "
    "command's result): everything in it is deleted once the cluster is up (a folder holding an input of a "
    "trial is still refused; a batch folder is filled in, --force or not)"
)


def add_output_options(parser, force_help: str = FORCE_HELP) -> None:
    """``--force``: the one option every command that writes a result folder shares (see :func:`output_folder`)."""
    parser.add_argument("--force", action="store_true", help=force_help)


def add_plots_option(parser, default: str = DEFAULT_PLOTS, about: str = "") -> None:
    """``--plots all|summary|none`` for the gait runs (:data:`tlem.output.plotting.PLOTS`); ``about``: words on the
    default after the choices."""
    words = {p: f"{p} (default)" if p == default else p for p in PLOTS}
    parser.add_argument(
        "--plots",
        choices=tuple(PLOTS),
        default=default,
        help=f"which figures to draw: {words['all']}, {words['summary']} (angles_moments.png and contact_forces.png, "
        f"about a quarter of the drawing) or {words['none']}; the tables, summary.json and the viewer file are "
        f"written in every case{about}",
    )


FILE_FORCE_HELP = "replace the output file even if tlem did not write it"


def add_file_output_options(parser) -> None:
    """``--force`` for the commands that write single files (see :func:`output_file`)."""
    parser.add_argument("--force", action="store_true", help=FILE_FORCE_HELP)


def output_file(args, path, option: str = "--out"):
    """One output file checked before the computation (:func:`tlem.output.folders.prepare_output_file`): a file
    tlem wrote (its header, page title or PNG text says so) is replaced, any other only with ``--force``."""
    return prepare_output_file(path, force=getattr(args, "force", False), option=option)


def output_folder(args, *inputs):
    """``args.out`` checked before the computation (:func:`tlem.output.folders.prepare_output`): refused when it
    is a folder that is not a tlem result (unless ``--force``), when any of ``inputs`` lies inside it, or when
    its parent cannot be written; leftovers of killed runs beside it are removed. Returns the absolute path."""
    out = prepare_output(args.out, force=getattr(args, "force", False), inputs=inputs)
    line = replacing(out)
    if line:
        print(line)  # said before the computation: what will go when this run's folder takes its place
    return out
