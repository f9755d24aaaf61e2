"""The one place that chooses matplotlib's backend: every plot tlem draws goes through :func:`pyplot`;
:func:`drawn_aside` draws some of a run's figures in a second process while this one draws the others."""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from contextlib import contextmanager

#: ``--plots`` (``tlem run``, ``demo``, ``batch``): every figure (the default), the two a gait lab reads first, or none;
#: the tables, summary.json and the viewer file are written in every case, and summary.json's ``plots`` says which
#: figures were drawn (tlem.output.gait.write_results)
PLOTS = {
    "all": "every plot of tlem.output.gait_plots, and emg.png where EMG channels map to muscles",
    "summary": "angles_moments.png and contact_forces.png only",
    "none": "no plots",
}
DEFAULT_PLOTS = "all"
#: ``tlem batch``'s (and ``run_batch``'s) default: no per-trial figure. A session's figures are its cohort plots
#: (``OUT/cohort/``, drawn in every case); a trial's own figures would be most of its time (drawn by a worker, one
#: process: ~2.5 s of ~3.5 s with every plot, docs/performance.md), and ``--plots summary|all`` draws them
DEFAULT_BATCH_PLOTS = "none"


def pyplot():
    """``matplotlib.pyplot`` on the non-interactive Agg backend (files only, no display needed).

    matplotlib is imported here, on first use, because it takes ~0.3 s and most commands draw nothing.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


# an axes title's height given (the default's place: no x tick labels on top): matplotlib then need not measure the tick
# labels of every axes to place its title, a fifth of a plot's drawing
TITLE_Y = 1.0


def fixed_layout(
    fig, *, left: float, right: float, bottom: float, top: float, wspace: float = 0.0, hspace: float = 0.0
) -> None:
    """Fixed margins and gaps in inches (``top``: from the figure's top edge to the axes, the suptitle's lines
    inside it): the plots' layout set once instead of ``tight_layout``, which measures every text of the figure
    and was two thirds of a plot's cost (scripts/bench_plots.py)."""
    width, height = fig.get_size_inches()
    grid = fig.axes[0].get_subplotspec().get_gridspec()
    rows, cols = grid.get_geometry()
    axes_w = (width - left - right - (cols - 1) * wspace) / cols
    axes_h = (height - top - bottom - (rows - 1) * hspace) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        bottom=bottom / height,
        top=1 - top / height,
        wspace=wspace / axes_w,
        hspace=hspace / axes_h,
    )


def top_title(fig, text: str, fontsize: float = 9) -> float:
    """The figure's title at its top edge; returns its height in inches (its lines at 1.25 x the font size)."""
    fig.suptitle(text, fontsize=fontsize, y=1 - 0.06 / fig.get_size_inches()[1], va="top")
    return 0.06 + (text.count("\n") + 1) * 1.25 * fontsize / 72


def can_draw_aside() -> bool:
    """Whether :func:`drawn_aside` uses a second process: on Linux (a forked process shares the results in
    memory, nothing is pickled), with more than one CPU, in a process of one thread (a fork copies only the
    calling thread, and a lock another thread held would stay locked in the copy: Dask workers, notebooks draw
    here) that is not daemonic (a multiprocessing worker may not start one; a batch's trials use the CPUs)."""
    return (
        sys.platform.startswith("linux")
        and (os.cpu_count() or 1) > 1
        and threading.active_count() == 1
        and not multiprocessing.current_process().daemon
        and "fork" in multiprocessing.get_all_start_methods()
    )


WAIT_S = 300.0  # s: a drawing process not done by then is stopped, and its figures are drawn here
# blocked across the fork, so that the process never runs the parent's handlers (which raise: a traceback) before
# _draw has set its own
_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM, signal.SIGHUP}


def _draw(job) -> None:
    # the parent handles Ctrl-C and SIGTERM (and stops this process); nothing here may print a traceback or
    # run the parent's clean-up: any failure is the exit status, and the parent draws the figures itself
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for signum in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, _STOP_SIGNALS)
    try:
        job()
    except BaseException:  # noqa: BLE001 - reported by the exit status; the parent draws them again
        os._exit(1)
    os._exit(0)


@contextmanager
def drawn_aside(job, aside: bool = True, draws: bool = True):
    """Run ``job`` (a callable drawing figures into files) in a forked process while the ``with`` body draws
    the others, and wait for it at the end; where that cannot be (:func:`can_draw_aside`, ``aside`` False) or
    the process fails, ``job`` runs here after the body. The files are the same either way: Agg draws the same
    pixels in both processes. An exception in the body (Ctrl-C, SIGTERM) stops the process before it goes on.
    ``draws`` False: ``job`` writes files without drawing (tables), matplotlib is not imported for it."""
    process = None
    try:
        if aside and can_draw_aside():
            if draws:
                pyplot()  # imported before the fork: the process starts with matplotlib loaded
            blocked = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)
            try:
                process = multiprocessing.get_context("fork").Process(target=_draw, args=(job,), daemon=True)
                process.start()
            except OSError:  # no process to be had (limits): draw here
                process = None
            finally:  # a signal that came meanwhile is delivered here: the process is stopped below
                signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
        yield
        if process is not None:
            process.join(WAIT_S)
            if process.exitcode == 0:
                return
    except BaseException:  # Ctrl-C or SIGTERM, in the body or while waiting: nothing may write on afterwards
        if process is not None:
            process.terminate()
            process.join()
        raise
    if process is not None:  # failed or hung: the figures are drawn here
        process.terminate()
        process.join()
    job()
