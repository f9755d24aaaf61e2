"""``read_trial``: one entry point for every supported input."""

from __future__ import annotations

import inspect
import os
from pathlib import Path

from tlem.errors import TlemError
from tlem.io.c3d import read_c3d
from tlem.io.csv import read_csv
from tlem.io.opensim import read_external_loads, read_opensim_trial
from tlem.io.trial import Trial

_C3D_OPTIONS = set(list(inspect.signature(read_c3d).parameters)[1:])
_TEXT_OPTIONS = {"cop_threshold"}  # the keyword of read_opensim_trial and read_csv


def _datafile(loads: Path) -> Path:
    """The ground-reaction table an ExternalLoads ``.xml`` names, which must exist."""
    _, datafile = read_external_loads(loads)
    if datafile is None:
        raise TlemError("the ExternalLoads file names no datafile", loads)
    if not datafile.is_file():
        raise TlemError(
            f"the ExternalLoads file's datafile {datafile} does not exist (a relative name is taken beside the .xml)",
            loads,
        )
    return datafile


# why a ground-reaction file given beside a trial (--grf, --loads) cannot be used with it, by the trial's kind
_OWN_GROUND_REACTIONS = {
    ".c3d": "a .c3d trial carries its own force plates",
    ".csv": "a .csv trial carries its own ground reactions (its force columns)",
    ".mot": "the trial given is a ground-reaction table itself",
    ".sto": "the trial given is a ground-reaction table itself",
    ".xml": "the trial given is an ExternalLoads file itself (its datafile is read)",
}


def _check_ground_reaction_files(path: Path, grf, loads) -> None:
    """``grf`` goes with a ``.trc`` only, ``loads`` with a ``.trc``, ``.mot`` or ``.sto``: given with another kind
    of trial it was silently left unread (a .c3d run with --grf FILE gave the plates' results, while summary.json
    recorded the file as an input)."""
    ext = path.suffix.lower()
    if grf is not None and ext in _OWN_GROUND_REACTIONS:
        raise TlemError(
            f"--grf {grf}: {_OWN_GROUND_REACTIONS[ext]}; a ground-reaction file goes with a .trc trial only "
            "(leave --grf FILE out)",
            path,
        )
    if loads is not None and ext in (".c3d", ".csv", ".xml"):
        raise TlemError(
            f"--loads {loads}: {_OWN_GROUND_REACTIONS[ext]}; an ExternalLoads file goes with a .trc trial or a "
            ".mot/.sto table only (leave --loads out)",
            path,
        )
    if loads is not None and not Path(loads).is_file():  # else unread where no ground-reaction table is found
        raise TlemError("no such file (--loads)", loads)


def read_trial(
    path: str | Path,
    *,
    grf: str | Path | None = None,
    loads: str | Path | None = None,
    kinetics: bool = False,
    **options,
) -> Trial:
    """Read a gait trial in the lab frame (SI units).

    Parameters
    ----------
    path:
        ``.c3d``; ``.trc`` (markers; ground reactions from ``grf``, or from ``<stem>_grf.mot`` next
        to it when present); ``.mot``/``.sto`` (ground reactions only); an ExternalLoads ``.xml``
        (reads its ``datafile``); ``.csv`` (the tlem layout).
    grf:
        Ground-reaction ``.mot`` (or an ExternalLoads ``.xml`` naming one) for a ``.trc``; refused for the other
        kinds, which carry their own ground reactions (a ``.c3d``'s force plates) or are them.
    loads:
        ExternalLoads ``.xml`` mapping the ``.mot`` columns to feet; found next to the ``.mot``
        (same stem) when not given. For a ``.trc``, ``.mot`` or ``.sto``.
    kinetics:
        Raise TlemError if the trial has no force plates / ground reactions.
    options:
        Passed to the format's reader (e.g. ``cop_threshold``, ``moment_units`` for C3D).

    Returns
    -------
    Trial
        ``trial.metadata["files_found"]`` lists files found next to ``path``.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TlemError(
            f"a trial is read from a file path (str or Path), not from a value of type {type(path).__name__}"
        )
    path = Path(path)
    unknown = sorted(set(options) - (_C3D_OPTIONS if path.suffix.lower() == ".c3d" else _TEXT_OPTIONS))
    if unknown:
        raise TlemError(
            f"reading option(s) {', '.join(unknown)} do not apply to a {path.suffix or 'suffix-less'} file "
            f"(allowed: {', '.join(sorted(_C3D_OPTIONS if path.suffix.lower() == '.c3d' else _TEXT_OPTIONS))})",
            path,
        )
    if not path.exists():
        raise TlemError("no such file", path)
    if path.is_dir():
        raise TlemError("is a directory, not a file", path)
    ext = path.suffix.lower()
    _check_ground_reaction_files(path, grf, loads)
    found = []
    if ext == ".c3d":
        trial = read_c3d(path, **options)
    elif ext in (".trc", ".mot", ".sto", ".xml"):
        markers = path if ext == ".trc" else None
        if ext == ".xml":
            grf, loads = _datafile(path), path
        elif grf is not None and Path(grf).suffix.lower() == ".xml" and loads is None:
            grf, loads = _datafile(Path(grf)), Path(grf)  # --grf LOADS.xml: its datafile holds the ground reactions
        elif ext in (".mot", ".sto"):
            grf = path
        if ext == ".trc" and grf is None:
            guess = path.with_name(path.stem + "_grf.mot")
            if guess.exists():
                grf = guess
                found.append(str(guess))
        if grf is not None and loads is None:
            guess = Path(grf).with_suffix(".xml")
            if guess.exists():
                loads = guess
                found.append(str(guess))
        trial = read_opensim_trial(markers, grf, loads, **options)
    elif ext == ".csv":
        trial = read_csv(path, **options)
    else:
        raise TlemError(f"unknown file type {ext or '(none)'!r}: expected .c3d, .trc, .mot, .sto, .xml or .csv", path)
    if kinetics and not trial.plates:
        raise TlemError("kinetics asked for, but the file has no force plates or ground reactions", path)
    if found:
        trial.metadata["files_found"] = found
    return trial
