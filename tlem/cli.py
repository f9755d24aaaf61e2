"""The ``tlem`` command line.

Each subcommand lives in its own module under :mod:`tlem.commands` and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (a callable taking the parsed
arguments and returning an exit status). Modules are found automatically, so adding a command
means adding one file.
"""

from __future__ import annotations

import argparse
import atexit
import contextlib
import importlib
import os
import pkgutil
import re
import signal
import sys
import threading

import tlem
import tlem.commands
from tlem.errors import TlemError
from tlem.output import folders

# options whose values may start with "-" (a negative START): `--time -5:-1` is joined into `--time=-5:-1`
# before argparse sees it, which would take "-5:-1" for an option
NEGATIVE_RANGE = re.compile(r"-[0-9.]+(?:[eE][-+]?[0-9]+)?:.*")
NEGATIVE_VALUE_OPTIONS = {
    "--time": NEGATIVE_RANGE,
    "--range": NEGATIVE_RANGE,
    "--static-time": NEGATIVE_RANGE,
    "--vertical": re.compile(r"-[xyzXYZ]"),  # `tlem inspect --vertical -y`: the lab's up axis, pointing down y
}


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM or SIGHUP, so that the temporary folders and the viewer's
    server are cleaned up on the way out as on Ctrl-C (``BaseException``: no ``except Exception`` eats it)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


_SWALLOWED: list[int] = []  # a Terminated that Python discarded (raised inside a finalizer), to raise again


def _terminate(signum, frame):
    for other in (signal.SIGTERM, signal.SIGHUP):  # a second signal must not interrupt the cleaning up
        signal.signal(other, signal.SIG_IGN)
    raise Terminated(signum)


def _unraisable(info, previous=sys.unraisablehook):
    """A signal handler's exception raised while Python runs a finalizer (a weakref callback, ``__del__``) is
    discarded ("Exception ignored in ..."), and with SIGTERM then ignored the run would go on to the end. Such a
    Terminated is raised again a moment later from ordinary code (``_raise_again``, on SIGALRM)."""
    if isinstance(info.exc_value, Terminated) and hasattr(signal, "setitimer"):
        _SWALLOWED.append(info.exc_value.signum)
        signal.setitimer(signal.ITIMER_REAL, 0.001)
        return
    previous(info)


def _raise_again(signum, frame):
    if _SWALLOWED:
        raise Terminated(_SWALLOWED.pop())


@contextlib.contextmanager
def termination_handlers():
    """SIGTERM and SIGHUP raise :class:`Terminated` in the main thread for the time of a command (and are
    ignored while it cleans up); a Terminated discarded by a finalizer is raised again. Restored afterwards.
    Outside the main thread (where signals cannot be set) nothing changes."""
    previous, hook = {}, sys.unraisablehook
    try:
        for signum in (signal.SIGTERM, signal.SIGHUP):
            previous[signum] = signal.signal(signum, _terminate)
        if hasattr(signal, "SIGALRM"):
            previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, _raise_again)
        sys.unraisablehook = _unraisable
    except ValueError:  # not the main thread: the signals stay as they are
        pass
    try:
        yield
    finally:
        sys.unraisablehook = hook
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        _SWALLOWED.clear()


def join_negative_values(argv: list[str]) -> list[str]:
    """``["--time", "-5:-1"]`` -> ``["--time=-5:-1"]`` (also ``--range``, ``--static-time``, and ``--vertical -y``),
    other arguments unchanged."""
    out: list[str] = []
    i = 0
    while i < len(argv):
        value = NEGATIVE_VALUE_OPTIONS.get(argv[i])
        if value is not None and i + 1 < len(argv) and value.fullmatch(argv[i + 1]):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


class Parser(argparse.ArgumentParser):
    """argparse's parser with a one-line error (``tlem run: error: argument --mass: invalid float value: 'abc'``
    and where to read the options) instead of the usage block before it; exit status 2 as argparse's."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (the options: {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:

    parser = Parser(
        prog="tlem",
        description="The Twente Lower Extremity Model (TLEM 2.0) on Pinocchio.",
    )
    parser.add_argument("--version", action="version", version=f"tlem {tlem.__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(tlem.commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"tlem.commands.{info.name}")
        if hasattr(module, "register"):
            module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = join_negative_values(list(sys.argv[1:] if argv is None else argv))
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    folders.COMMAND_LINE[:] = argv  # recorded in the marker file of the folders this command writes
    folders._SEEN.clear()  # the output folders' states are this command's
    try:
        return _command(args)
    finally:
        folders.release_locks()  # the output folders' locks of this command, also when it failed


def _command(args) -> int:
    """Run the parsed command: its status, or a TlemError, an interruption or a full disk turned into one line."""
    try:
        with termination_handlers():
            status = args.func(args)
    except TlemError as error:
        print(f"tlem {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tlem {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as stop:
        print(f"tlem {args.command}: stopped by {signal.Signals(stop.signum).name}", file=sys.stderr)
        return 128 + stop.signum
    except BrokenPipeError:
        # the reader of stdout went away (`tlem inspect FILE | head`): stop quietly, as other command-line tools do;
        # point stdout at devnull so that the interpreter's own flush at exit does not raise again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    except OSError as error:
        if error.errno not in folders.DEVICE_ERRORS:
            raise
        # a full disk (or quota, read-only device) while writing a single file: one line naming it, as for folders
        print(
            f"tlem {args.command}: error: {error.filename or 'writing'}: cannot be written "
            f"({error.strerror or error}): free some space or write elsewhere",
            file=sys.stderr,
        )
        return 2
    return int(status or 0)


def console() -> None:
    """The ``tlem`` console script: :func:`main`, then the process ends without tearing the interpreter down.

    Python's own exit frees every imported module's objects one by one (matplotlib, scipy, numba, pandas): ~0.9 s
    of a ~6 s ``tlem demo`` on a 2-core machine, after the command is done (docs/performance.md). Here the
    ``atexit`` handlers still run (multiprocessing's, weakref finalizers', logging's), the standard streams are
    flushed after them, and :func:`os._exit` ends the process with the command's status. Where a thread other than
    the main one still runs, or the command raised (a bug: its traceback), Python exits as usual. ``main()`` called
    from Python (tests, notebooks) is unchanged."""
    try:
        status = main()
    except SystemExit as stop:  # argparse's --help, --version and usage errors
        if stop.code is None or isinstance(stop.code, int):
            status = stop.code or 0
        else:
            print(stop.code, file=sys.stderr)
            status = 1
    if threading.active_count() > 1:
        sys.exit(status)
    atexit._run_exitfuncs()  # noqa: SLF001 - private, in CPython since 2.x: what a normal exit runs before the teardown
    try:
        if sys.stdout is not None:  # None: started with stdout closed (`tlem ... >&-`)
            sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (`tlem inspect FILE | head`): as _command does
        status = 128 + signal.SIGPIPE
    with contextlib.suppress(OSError):  # stderr closed by the caller: nothing left to tell it
        if sys.stderr is not None:
            sys.stderr.flush()
    os._exit(status)


if __name__ == "__main__":
    console()
