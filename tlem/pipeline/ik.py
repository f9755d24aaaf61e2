"""An inverse-kinematics run on a scaled model, callable from Python (``tlem ik`` calls it and writes the files).

The trial is read and its markers low-pass filtered; the markers the model can fit are chosen
(:func:`tlem.stages.inverse_kinematics.placement_for_trial`) and weighted (``weights``, or an OpenSim IK set-up's
marker and coordinate tasks, :func:`tlem.stages.ik_setup.apply_ik_setup`); the frames inside the time window that
have enough markers (:func:`tlem.stages.usable_frames.usable_span`) are fitted by
:class:`tlem.stages.inverse_kinematics.InverseKinematics`, and the report made
(:func:`tlem.stages.inverse_kinematics.ik_report`). Writing is :func:`tlem.output.inverse_kinematics.write_ik_results`.

>>> run = run_ik("walk.trc", "subject01_model", time_range=(0.6, 1.4))   # doctest: +SKIP
>>> run.result.coordinates.shape, run.report["rms_mm"]["median"]          # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tlem.errors import TlemError, about
from tlem.io.opensim_setup import read_ik_setup
from tlem.io.prepare import prepare
from tlem.io.read import read_trial
from tlem.io.trial import Trial
from tlem.model.build import TlemModel
from tlem.model.load import load_model
from tlem.model.markersets import load_markerset
from tlem.pipeline.arguments import check_ik_arguments
from tlem.pipeline.settings import IK_FLAG_MM, RunSettings
from tlem.stages.ik_setup import apply_ik_setup, describe
from tlem.stages.inverse_kinematics import IKResult, InverseKinematics, ik_report, placement_for_trial, reweighted
from tlem.stages.usable_frames import usable_span

__all__ = ["IKRun", "parse_locks", "run_ik"]


@dataclass
class IKRun:
    """An IK run: ``result`` (q, coordinates, residuals per fitted frame), ``report`` (plain data, ``report.md``'s and
    the terminal's; its ``warnings`` include ``notes``), the trial and model it ran on, the ``placement`` fitted,
    the markers ``left_out`` (``not_in_model``, ``empty``, ``weight_zero``), the fitted ``frames``, ``seconds`` of
    fitting, ``notes`` (frames skipped, a window past the trial) and the IK set-up's ``setup_notes`` (None without)."""

    result: IKResult
    report: dict
    trial: object
    model: TlemModel
    placement: object
    left_out: dict
    frames: int
    seconds: float
    notes: list[str]
    setup_notes: dict | None


def run_ik(
    trial,
    model,
    *,
    markerset=None,
    weights: dict[str, float] | None = None,
    ik_setup=None,
    time_range: tuple[float | None, float | None] = (None, None),
    locked_deg: dict[str, float] | None = None,
    limit_margin_deg: float = RunSettings.ik_limit_margin_deg,
    marker_cutoff_hz: float = RunSettings.marker_cutoff_hz,
    max_iterations: int = 30,
    flag_mm: float = IK_FLAG_MM,
    progress=None,
) -> IKRun:
    """Inverse kinematics of ``trial`` (a file with markers, or a :class:`tlem.io.trial.Trial` in the lab frame, built
    in Python or read with :func:`tlem.io.read_trial`) on ``model`` (a ``tlem scale`` folder or a
    :class:`tlem.model.build.TlemModel`); see the module doc.

    ``markerset``: restrict to / reweight by this marker set (name or TOML; default the model's markers);
    ``weights``: marker -> weight (0 leaves it out); ``ik_setup``: an OpenSim InverseKinematicsTool XML (its weights,
    coordinate tasks and time range; ``weights`` and ``time_range`` override it); ``time_range``: (first, last) s,
    None for an open side (None: both open); ``locked_deg``: coordinate -> value held, deg; ``limit_margin_deg``:
    every joint range widened by this on both sides; ``marker_cutoff_hz``: zero-lag Butterworth cut-off (0:
    unfiltered); ``max_iterations``: Gauss-Newton steps per frame; ``flag_mm``: the report flags frames above this RMS
    residual; ``progress(i, n)``: called as frames are fitted. Errors are :class:`tlem.errors.TlemError` naming the
    file; an argument of the wrong kind is one before anything is read
    (:func:`tlem.pipeline.arguments.check_ik_arguments`).
    """
    trial, time_range, weights, locked_deg = check_ik_arguments(
        trial,
        model,
        markerset=markerset,
        weights=weights,
        ik_setup=ik_setup,
        time_range=time_range,
        locked_deg=locked_deg,
        limit_margin_deg=limit_margin_deg,
        marker_cutoff_hz=marker_cutoff_hz,
        max_iterations=max_iterations,
        flag_mm=flag_mm,
        progress=progress,
    )
    setup = read_ik_setup(ik_setup) if ik_setup else None
    model_path = None if isinstance(model, TlemModel) else str(model)
    if model_path is not None:
        model = load_model(model_path)
    trial_path = trial.path if isinstance(trial, Trial) else trial  # the errors name its file (None: built in Python)
    raw = trial if isinstance(trial, Trial) else read_trial(trial)
    trial = prepare(raw, cutoff={"markers": marker_cutoff_hz or None, "forces": None})
    if trial.markers is None:
        raise TlemError("the trial has no markers", trial_path)
    chosen = load_markerset(markerset, model.dataset) if markerset else None
    names = trial.markers.names
    empty = [n for i, n in enumerate(names) if not np.isfinite(trial.markers.positions[:, i]).any()]
    with about(trial_path):  # a marker set or a weight that does not fit is about this trial's markers
        placement, left_out = placement_for_trial(model, [n for n in names if n not in empty], chosen)
    left_out["empty"] = empty
    tasks, setup_notes = {}, None
    if setup is None:
        with about(trial_path):
            placement, left_out["weight_zero"] = reweighted(placement, weights or {})
    else:
        placement, tasks, setup_notes = apply_ik_setup(setup, placement, model, weights or {})
        left_out["weight_zero"] = setup_notes["markers_weight_zero"] + setup_notes["markers_without_task"]
    start_s, end_s = time_range
    if setup is not None and setup.time_range is not None and start_s is None and end_s is None:
        start_s, end_s = setup.time_range
    measured = np.stack([trial.markers[n] for n in placement.names], axis=1)
    sel, window_note = _window(trial.markers.time, start_s, end_s, trial_path)
    locked = {name: np.radians(value) for name, value in (locked_deg or {}).items()}
    ik = InverseKinematics(
        model,
        placement,
        max_iterations=max_iterations,
        locked=locked,
        limit_margin=np.radians(limit_margin_deg),
        coordinate_tasks=tasks,
    )
    try:  # frames without (enough) markers are skipped and named
        frames, skipped = usable_span(measured, trial.markers.time, sel)
    except TlemError as error:
        raise TlemError(error.message, trial_path) from None
    sel = np.zeros(len(sel), bool)
    sel[frames] = True
    n = int(sel.sum())
    start = time.perf_counter()
    with about(trial_path):
        result = ik.solve(measured[sel], trial.markers.time[sel], progress=progress)
    elapsed = time.perf_counter() - start
    report = ik_report(
        result, trial, placement, left_out, flag_mm, model_path if model_path is not None else "", markerset, elapsed
    )
    notes = ([skipped] if skipped else []) + ([window_note] if window_note else [])
    notes += _underdetermined(model, placement, locked, tasks)
    report["warnings"] = list(notes)
    if setup_notes is not None:
        report["ik_setup"] = setup_notes
        report["warnings"] += describe(setup_notes)[1:]
    return IKRun(result, report, trial, model, placement, left_out, n, elapsed, notes, setup_notes)


def _underdetermined(model, placement, locked: dict, tasks) -> list[str]:
    """A note when the markers (3 coordinates each, weight > 0) and the coordinate tasks give fewer equations than
    the coordinates left free: such a fit's small residual says nothing of the angles (5 markers of another lab's
    set for the model's 21 coordinates gave a 0.7 mm median and no word)."""
    markers = int(np.count_nonzero(np.asarray(placement.weights, float) > 0))
    equations = 3 * markers + len(tasks or ())
    free = model.pin_model.nv - len(locked)
    if equations >= free:
        return []
    return [
        f"the fit is underdetermined: {markers} markers ({3 * markers} coordinates"
        + (f" and {len(tasks)} coordinate tasks" if tasks else "")
        + f") for {free} free coordinates: its residual says nothing of the angles, which come from the start and "
        "the joint limits (a marker set that fits the trial's labels: --markerset)"
    ]


def _window(t: np.ndarray, start_s: float | None, end_s: float | None, trial_path) -> tuple[np.ndarray, str | None]:
    """The frames of times ``t`` (s) inside ``start_s``..``end_s`` (None: an open side), and a note when the window
    reaches past them; a TlemError when no frame is inside."""
    if start_s is None and end_s is None:
        return np.ones(len(t), bool), None
    sel = (t >= (start_s if start_s is not None else -np.inf)) & (t <= (end_s if end_s is not None else np.inf))
    if not sel.any():
        window = f"{'' if start_s is None else f'{start_s:g}'}:{'' if end_s is None else f'{end_s:g}'} s"
        raise TlemError(
            f"no frames in the requested time range {window} (the trial's frames run {t[0]:.3f}–{t[-1]:.3f} s)",
            trial_path,
        )
    past = [
        f"{v:g} s"
        for v, beyond in (
            (start_s, start_s is not None and start_s < t[0] - 1e-9),
            (end_s, end_s is not None and end_s > t[-1] + 1e-9),
        )
        if beyond
    ]
    if not past:
        return sel, None
    return sel, (
        f"the time range reaches past the trial's frames ({t[0]:.3f}–{t[-1]:.3f} s; asked "
        f"{' and '.join(past)}): only the frames inside it are fitted"
    )


def parse_locks(items) -> dict[str, float]:
    """``COORD=DEG`` texts (``--lock``) -> coordinate -> deg (an empty value is 0)."""
    locked = {}
    for item in items or []:
        name, _, value = item.partition("=")
        try:
            locked[name] = float(value or 0.0)
        except ValueError:
            raise TlemError(f"--lock expects COORD=DEG, got {item!r}") from None
    return locked
