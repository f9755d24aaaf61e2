"""A batch session: the trials of a lab's session file, each with its run's inputs and settings.

The session file is TOML (a ``[defaults]`` table and one ``[[trial]]`` table per trial) or CSV (one row
per trial, a header naming the columns). The keys, the same in both:

``trial``            the walking trial (required); paths are relative to the session file
``name``             the trial's result folder under ``--out``, one plain folder name (default: the trial's file
                     name without suffix)
``subject``          the subject (default: the static trial's name, else the trial's); cohort plots are per subject
``static``, ``static_time``, ``mass``, ``height``, ``markerset``, ``coordinates``, ``coordinates_model``,
``ik_setup``, ``grf``, ``time``, ``criterion``, ``bounds``, ``sigma``, ``weight``   as the options of
                     ``tlem run`` (``time`` START:STOP;
                     ``weight`` "MARKER=W MARKER=W")

The trials of one subject must agree on the static trial, mass, height and marker set (one subject, one
scaled model, made once per worker process and shared by the subject's trials: :func:`scaling_hash`).
:func:`input_hash` fingerprints a trial's inputs (file contents) and settings: the batch
skips a trial whose result folder holds the same fingerprint (``summary.json``, ``batch.input_hash``).

**Running a session**: :func:`run_batch` (``tlem.run_batch``) submits one task per trial (:func:`run_trial`) to a ``dask.distributed`` cluster: a
``LocalCluster`` of worker processes with one thread each by default, or the scheduler at ``scheduler``
(``tcp://HOST:PORT``: a ``dask scheduler`` with its workers, dask-jobqueue, dask-kubernetes). A task
runs :func:`tlem.pipeline.gait.run_gait` and writes the result folder ``OUT/<name>/`` with
:func:`tlem.output.gait.write_results` (atomically: a folder appears complete or not at all).

- **Resumable**: a trial whose folder holds a complete result with the same
  :func:`tlem.pipeline.batch.input_hash` (``summary.json``: ``batch.input_hash``) is skipped, before
  any cluster is started (a finished session reruns in seconds). The check runs inside the task too, so a task run again after its worker died once it had written
  (the scheduler reschedules the tasks of a lost worker) does not write the result a second time.
- **One scaled model per subject**: a worker process scales a subject's model with the first of its trials
  and reuses it for the subject's other trials (:func:`run_spec`; a model cannot be sent between processes,
  so with N workers a subject is scaled at most N times).
- **Isolated failures**: a task never raises; a trial's :class:`tlem.errors.TlemError` (or any other
  exception, one line) is its report row's error. A trial whose worker dies repeatedly
  (``distributed.scheduler.allowed-failures``) is reported failed, the others go on.
- **Report** (:mod:`tlem.output.batch`): ``OUT/batch_report.csv`` (trial, subject, status done/skipped/failed, seconds, the run's
  plausibility warnings (their number, and the messages joined by `` | ``), the verdict, error, folder, input hash), printed
  as a table; the DataFrame is returned.
- **Cohort** (:mod:`tlem.output.batch`): the trials' ``cycles.csv`` (:mod:`tlem.output.cycles`) concatenated, with mean ± SD plots
  per subject and for the session, in ``OUT/cohort/`` (:mod:`tlem.output.cohort`).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import time as clock
import tomllib
import uuid
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

import tlem
from tlem.errors import TlemError
from tlem.output import batch as batch_report
from tlem.output.folders import forced, is_tlem_result, prepare_output, release_lock
from tlem.output.plotting import DEFAULT_BATCH_PLOTS, DEFAULT_PLOTS, PLOTS
from tlem.pipeline.cluster import drawn_on, local_workers, session_client
from tlem.pipeline.settings import RunSettings

if TYPE_CHECKING:  # the run's modules are imported where a trial runs: the command's own process needs none
    from tlem.pipeline.results import GaitResults
    from tlem.stages.calibration import ScaledModel

KEYS = (
    "trial",
    "name",
    "subject",
    "static",
    "static_time",
    "mass",
    "height",
    "markerset",
    "coordinates",
    "coordinates_model",
    "ik_setup",
    "grf",
    "time",
    "criterion",
    "bounds",
    "sigma",
    "weight",
)
PATH_KEYS = ("trial", "static", "coordinates", "ik_setup", "grf")
SUBJECT_KEYS = ("static", "static_time", "mass", "height", "markerset")  # one scaled model per subject


@dataclass(frozen=True)
class TrialSpec:
    """One trial of a session: everything :func:`tlem.pipeline.gait.run_gait` is given."""

    name: str
    subject: str
    trial: Path
    static: Path | None = None
    mass: float | None = None
    height: float | None = None
    markerset: str | None = None
    coordinates: Path | None = None
    coordinates_model: str | None = None
    ik_setup: Path | None = None
    grf: Path | None = None
    time_range: tuple[float, float] | None = None
    static_time: tuple[float, float] | None = None
    settings: RunSettings = field(default_factory=RunSettings)

    def run_arguments(self) -> dict:
        """Keyword arguments of :func:`tlem.pipeline.gait.run_gait` (besides the trial)."""
        return {
            "static": self.static,
            "mass": self.mass,
            "height": self.height,
            "markerset": self.markerset,
            "coordinates": self.coordinates,
            "grf": None if self.grf is None else str(self.grf),
            "coordinates_model": self.coordinates_model,
            "ik_setup": self.ik_setup,
            "settings": self.settings,
            "time_range": self.time_range,
            "static_time": self.static_time,
        }


def read_session(path) -> list[TrialSpec]:
    """The trials of a session file (TOML or CSV, see the module doc); one-line TlemErrors naming the file."""
    path = Path(path)
    if not path.is_file():
        raise TlemError("no such session file", path)
    suffix = path.suffix.lower()
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as error:
        raise TlemError(f"cannot read the session file ({error})", path) from None
    if suffix == ".toml":
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            raise TlemError(f"not a valid TOML file ({error})", path) from None
        unknown = set(data) - {"defaults", "trial"}
        if unknown:
            raise TlemError(
                f"unknown table(s) {', '.join(sorted(unknown))}: a session has [defaults] and [[trial]]", path
            )
        defaults = data.get("defaults", {})
        rows = data.get("trial", [])
        if not isinstance(defaults, dict) or not isinstance(rows, list):
            raise TlemError("[defaults] must be a table and [[trial]] an array of tables", path)
        rows = [defaults | row for row in rows]
    elif suffix == ".csv":
        reader = csv.DictReader(text.splitlines())
        if reader.fieldnames is None:
            raise TlemError("the session CSV is empty (it needs a header: trial,static,mass,...)", path)
        rows = [
            {k.strip(): v.strip() for k, v in row.items() if k is not None and v is not None and v.strip()}
            for row in reader
        ]
    else:
        raise TlemError("a session file is .toml or .csv", path)
    if not rows:
        raise TlemError("the session lists no trial", path)
    specs = [_spec(row, k, path) for k, row in enumerate(rows, start=1)]
    _check_unique(specs, path)
    return specs


def _spec(row: dict, number: int, session: Path) -> TrialSpec:
    where = f"trial {number}"
    unknown = sorted(set(row) - set(KEYS))
    if unknown:
        raise TlemError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(KEYS)})", session)
    if "trial" not in row:
        raise TlemError(f"{where}: no 'trial' (the walking trial's file)", session)
    paths = {k: _path(row[k], session, where, k) for k in PATH_KEYS if k in row}
    markerset = row.get("markerset")
    if markerset is not None:
        candidate = session.parent / str(markerset)
        markerset = str(candidate) if str(markerset).endswith(".toml") else str(markerset)
    try:
        settings = RunSettings(**_settings(row))
    except TlemError as error:
        raise TlemError(f"{where}: {error.message}", session) from None
    trial = paths["trial"]
    static = paths.get("static")
    subject = str(row.get("subject") or (static.stem if static is not None else trial.stem))
    return TrialSpec(
        name=str(row["name"]) if "name" in row else trial.stem,
        subject=subject,
        trial=trial,
        static=static,
        mass=_float(row, "mass", where, session),
        height=_float(row, "height", where, session),
        markerset=markerset,
        coordinates=paths.get("coordinates"),
        grf=paths.get("grf"),
        coordinates_model=None if row.get("coordinates_model") is None else str(row["coordinates_model"]),
        ik_setup=paths.get("ik_setup"),
        time_range=_window(row.get("time"), where, "time", session),
        static_time=_window(row.get("static_time"), where, "static_time", session),
        settings=settings,
    )


def _path(value, session: Path, where: str, key: str) -> Path:
    if not isinstance(value, str) or not value:
        raise TlemError(f"{where}: {key} must be a file name, got {value!r}", session)
    return (session.parent / value).resolve()


def _float(row: dict, key: str, where: str, session: Path) -> float | None:
    if key not in row:
        return None
    try:
        value = float(row[key])
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or isinstance(row[key], bool):
        raise TlemError(f"{where}: {key} must be a number, got {row[key]!r}", session)
    return value


def _window(text, where: str, key: str, session: Path):
    if text is None:
        return None
    try:
        start, stop = (float(x) for x in str(text).split(":"))
    except ValueError:
        raise TlemError(f"{where}: {key} expects START:STOP in seconds, got {text!r}", session) from None
    if not (math.isfinite(start) and math.isfinite(stop)) or stop <= start:
        raise TlemError(f"{where}: {key}: STOP must be after START, got {text!r}", session)
    return start, stop


def _settings(row: dict) -> dict:
    out = {}
    if "criterion" in row:
        out["criterion"] = str(row["criterion"])
    if "bounds" in row:
        out["bounds"] = str(row["bounds"])
    if "sigma" in row:
        try:
            out["sigma_n_cm2"] = float(row["sigma"])
        except (TypeError, ValueError):
            out["sigma_n_cm2"] = row["sigma"]  # RunSettings names the setting in its error
    if "weight" in row:
        weights = {}
        for item in str(row["weight"]).replace(",", " ").split():
            marker, _, value = item.rpartition("=")
            try:
                weights[marker] = float(value)
            except ValueError:
                weights[marker] = value
        out["ik_marker_weights"] = weights
    return out


def _check_unique(specs: list[TrialSpec], session: Path | None) -> None:
    """Each trial's result folder one plain folder name of its own in the batch folder; one subject, one model."""
    for number, spec in enumerate(specs, start=1):
        problem = batch_report.name_problem(spec.name)
        if problem:
            raise TlemError(
                f"trial {number} ({spec.trial.name}): name {spec.name!r} {problem}; a trial's 'name' (default: its "
                "file's name) is its result folder in --out: one plain folder name",
                session,
            )
    seen = {}
    for spec in specs:
        if spec.name in seen:
            raise TlemError(f"two trials write the result folder {spec.name!r}: give each a distinct 'name'", session)
        seen[spec.name] = spec
    subjects: dict[str, tuple] = {}
    for spec in specs:
        key = tuple(getattr(spec, k) for k in SUBJECT_KEYS)
        if subjects.setdefault(spec.subject, key) != key:
            raise TlemError(
                f"the trials of subject {spec.subject!r} differ in static, static_time, mass, height or "
                f"markerset: one subject has one scaled model",
                session,
            )


def input_files(spec: TrialSpec) -> list[Path]:
    """The files a trial's run reads: the trial and what :func:`tlem.io.read.read_trial` opens beside it (a
    ``.trc``'s ``<stem>_grf.mot``, a ground-reaction file's ``.xml``), the static trial, the coordinates, the
    IK set-up, the ground reactions, a marker-set file."""
    files = [spec.trial]
    grf = spec.grf
    if grf is None and spec.trial.suffix.lower() == ".trc":
        grf = spec.trial.with_name(spec.trial.stem + "_grf.mot")
    if grf is not None:
        files += [p for p in (Path(grf), Path(grf).with_suffix(".xml")) if p.is_file() and p not in files]
    files += [p for p in (spec.static, spec.coordinates, spec.ik_setup) if p is not None]
    if spec.markerset is not None and Path(spec.markerset).is_file():
        files.append(Path(spec.markerset))
    return files


def input_hash(spec: TrialSpec, plots: str = DEFAULT_BATCH_PLOTS) -> str:
    """SHA-256 of the run's inputs (file names and contents) and settings, and of tlem's version; ``plots``
    (``--plots``, default the batch's) too when not ``all``, so that a rerun asking for other plots runs the trial
    again."""
    digest = hashlib.sha256()
    description = {
        "tlem_version": tlem.__version__,
        "settings": spec.settings.as_dict(),
        "time_range": spec.time_range,
        "static_time": spec.static_time,
        "mass": spec.mass,
        "height": spec.height,
        "coordinates_model": spec.coordinates_model,
        "markerset": None if spec.markerset is None else Path(spec.markerset).name,
    }
    if plots != DEFAULT_PLOTS:  # every plot: the hash as before --plots existed (earlier results stay complete)
        description["plots"] = plots
    digest.update(json.dumps(description, sort_keys=True, default=str).encode())
    for path in input_files(spec):
        digest.update(path.name.encode() + b"\0")
        try:
            with open(path, "rb") as f:
                for block in iter(lambda: f.read(1 << 20), b""):
                    digest.update(block)
        except OSError:
            digest.update(b"<missing>")  # the run reports the missing file; the hash only has to differ
    return digest.hexdigest()


def scaling_hash(spec: TrialSpec) -> str | None:
    """SHA-256 of what the subject's scaled model depends on (static trial file, static_time, mass, height, marker
    set and its file, the cutoffs, tlem's version): trials with the same hash share one scaled model
    (:func:`tlem.pipeline.gait.scale_subject`). None where the trial scales a model of its own: no static trial
    (its first frames are the static), no mass given (the trial file's, or the static trial's plates weigh the
    subject: tlem.pipeline.motion.body_mass), or given coordinates (no scaling)."""
    if spec.static is None or spec.mass is None or spec.coordinates is not None:
        return None
    digest = hashlib.sha256()
    description = {
        "tlem_version": tlem.__version__,
        "static_time": spec.static_time,
        "mass": spec.mass,
        "height": spec.height,
        "markerset": spec.markerset,
        "cutoffs": [spec.settings.marker_cutoff_hz, spec.settings.force_cutoff_hz],
    }
    digest.update(json.dumps(description, sort_keys=True, default=str).encode())
    files = [spec.static] + (
        [Path(spec.markerset)] if spec.markerset is not None and Path(spec.markerset).is_file() else []
    )
    for path in files:
        digest.update(str(path).encode() + b"\0")
        try:
            digest.update(path.read_bytes())
        except OSError:
            digest.update(b"<missing>")  # scaling reports the missing file
    return digest.hexdigest()


# --- running a session on Dask -------------------------------------------------------------------------------------
SCALED_KEPT = 4  # subjects' scaled models a worker process keeps (the most recently used)
_scaled: OrderedDict[str, ScaledModel] = OrderedDict()  # per process: scaling_hash -> the subject's scaled model


def run_spec(spec: TrialSpec) -> GaitResults:
    """:func:`tlem.pipeline.gait.run_gait` of a trial, with its subject's scaled model made once per process.

    The model of a subject (:func:`tlem.pipeline.batch.scaling_hash`) is scaled by the first of its trials a
    process runs and kept for the others (``prepare_motion(scaled=...)``); a trial that scales a model of its
    own (no static trial, the mass from the file, given coordinates) runs as ``run_gait`` runs it.
    """
    from tlem.pipeline.arguments import check_run_arguments  # where a trial runs: `tlem batch` itself runs none
    from tlem.pipeline.gait import prepare_motion, run_gait, scale_subject, solve_muscles  # (its workers do)

    key = scaling_hash(spec)
    args = spec.run_arguments()
    if key is None:
        return run_gait(spec.trial, progress=False, **args)
    args["time_range"] = check_run_arguments(
        spec.trial,
        static=spec.static,
        mass=spec.mass,
        height=spec.height,
        markerset=spec.markerset,
        coordinates=spec.coordinates,
        grf=args["grf"],
        settings=spec.settings,
        time_range=spec.time_range,
    )
    scaled = _scaled.pop(key, None)
    seconds = None
    if scaled is None:
        started = clock.perf_counter()
        scaled = scale_subject(spec.static, spec.mass, spec.height, spec.markerset, spec.settings, spec.static_time)
        seconds = clock.perf_counter() - started
    _scaled[key] = scaled  # the most recently used last
    while len(_scaled) > SCALED_KEPT:
        _scaled.popitem(last=False)
    results = solve_muscles(prepare_motion(spec.trial, scaled=scaled, **args), settings=spec.settings)
    if seconds is not None:  # this trial scaled the model: its timing counts it, as a run_gait's does
        stage = results.summary["timing"]["scaling"]
        stage["seconds"] += seconds
        stage["frames"] = 1
        stage["frames_per_second"] = 1 / stage["seconds"]
    return results


def run_trial(spec: TrialSpec, out_root: str, plots: str = DEFAULT_BATCH_PLOTS) -> dict:
    """One trial: skipped if complete, else run and written to ``out_root/<name>`` (``plots``: which figures,
    :data:`tlem.output.plotting.PLOTS`); never raises (a row)."""
    started = clock.perf_counter()
    folder = Path(out_root) / spec.name
    row = batch_report.with_warnings(
        {
            "trial": spec.name,
            "subject": spec.subject,
            "status": "failed",
            "seconds": 0.0,
            "error": "",
            "folder": str(folder),
            "input_hash": "",
        },
        [],
    )
    try:
        digest = row["input_hash"] = input_hash(spec, plots)
        if batch_report.complete_result(folder, digest):
            row["status"] = "skipped"
            batch_report.with_warnings(
                row, batch_report.read_summary(folder).get("warnings"), batch_report.read_summary(folder).get("verdict")
            )
        else:
            if not spec.trial.is_file():
                raise TlemError("no such file", spec.trial)
            # before the computation: a folder that is not a tlem result is refused, killed runs' leftovers go
            prepare_output(folder, inputs=input_files(spec))
            results = run_spec(spec)
            results.summary["batch"] = {"input_hash": digest, "name": spec.name, "subject": spec.subject}
            from tlem.output.gait import write_results  # where a trial runs (a worker), as run_spec's imports

            write_results(results, folder, plots=plots)
            row["status"] = "done"
            batch_report.with_warnings(row, results.summary.get("warnings"), results.summary.get("verdict"))
    except TlemError as error:
        row["error"] = batch_report.one_line(error)
    except Exception as error:  # noqa: BLE001 - one trial's bug must not stop the batch; reported in its row
        row["error"] = batch_report.one_line(f"internal error: {type(error).__name__}: {error}")
    finally:
        release_lock(folder)  # a failed trial's lock: the worker process lives on
    if row["status"] == "failed" and is_tlem_result(folder):  # kept, not replaced: the row must not pass it off
        row["error"] += f" (its folder keeps an earlier result, of other inputs or settings: {spec.name}/summary.json)"
    row["seconds"] = clock.perf_counter() - started
    return row


def _prepare_out(out, specs: list[TrialSpec], session, force: bool) -> Path:
    """The batch folder checked as every output folder is (before anything runs)."""
    inputs = [session] + [p for spec in specs for p in input_files(spec)]
    return prepare_output(out, force=force, inputs=inputs, batch=True)


def run_batch(
    session,
    out,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    force: bool = False,
    progress: bool = True,
    plots: str = DEFAULT_BATCH_PLOTS,
) -> pd.DataFrame:
    """Run a session's trials (see the module doc) and return the batch report.

    ``session``: a session file (:func:`tlem.pipeline.batch.read_session`) or a list of
    :class:`tlem.pipeline.batch.TrialSpec`; ``out``: the batch folder; ``workers``: LocalCluster worker
    processes (default: the CPU count); ``scheduler``: an existing scheduler's address instead;
    ``client``: an existing ``distributed.Client`` instead of both; ``force``: as ``tlem run --force``;
    ``plots``: which figures each trial draws (:data:`tlem.output.plotting.PLOTS`; by default none,
    :data:`tlem.output.plotting.DEFAULT_BATCH_PLOTS`: the session's figures are its cohort plots).
    """
    if plots not in PLOTS:
        raise ValueError(f"plots must be one of {', '.join(PLOTS)}, not {plots!r}")
    given = isinstance(session, (list, tuple))
    specs = list(session) if given else read_session(session)
    if given:
        _check_unique(specs, None)
    out = _prepare_out(out, specs, None if given else session, force)
    replaced = forced(out)  # --force over a folder that is not a batch's: it goes, no trial in it is kept
    started = clock.perf_counter()
    rows, pending = [], []
    for spec in specs:  # complete results are skipped here already: a finished session needs no cluster
        digest = input_hash(spec, plots)
        if not replaced and batch_report.complete_result(out / spec.name, digest):
            rows.append(
                batch_report.with_warnings(
                    {
                        "trial": spec.name,
                        "subject": spec.subject,
                        "status": "skipped",
                        "seconds": 0.0,
                        "error": "",
                        "folder": str(out / spec.name),
                        "input_hash": digest,
                    },
                    batch_report.read_summary(out / spec.name).get("warnings"),
                    batch_report.read_summary(out / spec.name).get("verdict"),
                )
            )
        else:
            pending.append(spec)
    if progress and rows:
        print(f"{len(rows)} of {len(specs)} trials have a complete result of the same inputs and settings: skipped")
    order = [spec.name for spec in specs]
    if pending:
        if progress:
            where = (
                "the given Dask client"
                if client is not None
                else f"the Dask scheduler at {scheduler}"
                if scheduler is not None
                else f"a local cluster of {local_workers(workers)} worker processes"
            )
            print(f"{len(pending)} of {len(specs)} trials to run on {where} ...", flush=True)
        with session_client(client, workers, scheduler) as running:
            rows += _run_tasks(pending, out, running, progress, started, len(rows), len(specs), plots)
            report = batch_report.write_report(rows, order, out, draw=drawn_on(running))
    else:
        batch_report.make_batch_folder(out)
        report = batch_report.write_report(rows, order, out)
    if progress:
        batch_report.print_report(report, out, clock.perf_counter() - started, plots)
    return report


def _run_tasks(
    specs,
    out: Path,
    client,
    progress: bool,
    started: float,
    before: int,
    total: int,
    plots: str = DEFAULT_BATCH_PLOTS,
) -> list[dict]:
    """The trials' tasks on the client's cluster; their rows."""
    from distributed import as_completed  # on first use (tlem.pipeline.cluster)

    rows = []
    batch_report.make_batch_folder(out)
    tag = uuid.uuid4().hex[:8]  # keys unique to this batch: a rerun in one client must run the tasks again
    futures = {
        client.submit(run_trial, spec, str(out), plots, key=f"tlem-trial-{spec.name}-{tag}", pure=False): spec
        for spec in specs
    }
    for future in as_completed(futures):
        spec = futures[future]
        try:
            row = future.result()
        except Exception as error:  # noqa: BLE001 - KilledWorker and the like: this trial failed, go on
            row = batch_report.with_warnings(
                {
                    "trial": spec.name,
                    "subject": spec.subject,
                    "status": "failed",
                    "seconds": float("nan"),
                    "error": batch_report.one_line(f"the task was lost: {type(error).__name__}: {error}"),
                    "folder": str(out / spec.name),
                    "input_hash": "",
                },
                [],
            )
        rows.append(row)
        if progress:
            print(
                f"[{before + len(rows)}/{total}] {row['trial']:24s} {row['status']:8s} {row['seconds']:7.1f} s"
                f"   (batch {clock.perf_counter() - started:.0f} s)"
                + batch_report.warning_words(row)
                + (f"   {row['error']}" if row["error"] else ""),
                flush=True,
            )
    return rows
