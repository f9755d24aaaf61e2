"""Writing result folders: all or nothing, and never over a folder that is not a tlem result.

Every command that writes a folder (``tlem run``, ``demo``, ``scale``, ``ik``, ``strength``, ``scenario
run``) first calls :func:`prepare_output`, before any computation: the destination must not exist, or be
empty, or be a previous tlem result (it holds the marker file :data:`MARKER`, written into every result
folder); anything else is refused (``--force`` replaces it, but never when an input file of the run lies
inside it). A ``tlem batch`` folder (:func:`is_batch_folder`) is filled in by batches only: every other
command refuses it (``--force`` replaces it whole), and a batch refuses any other command's result. The
parent must be writable (tried by making and removing a folder there), and temporaries left by killed runs
(``.OUT.xxxxxxxx`` beside ``OUT`` holding the marker of a process that no longer runs, or older than a day)
are removed.

The folder is then built under a temporary name beside the destination (:func:`atomic_folder`) and
moved into place only when it is complete, so a failure never leaves a half-written result (and an
older complete one is replaced only then). The files and folders get the modes the umask gives
(``mkdtemp`` and ``mkstemp`` make them private otherwise). Single output files (``moment-arms``, ``render``,
``view --html``) go through :func:`prepare_output_file`. The rules in full: docs/output_safety.md.
"""

from __future__ import annotations

import atexit
import errno
import json
import os
import re
import shlex
import shutil
import socket
import stat
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import tlem
from tlem.errors import TlemError
from tlem.io.files import current_umask

MARKER = ".tlem-result"  # in every folder tlem writes: {"tlem_version", "command", "pid", "host", "created"}
BATCH = "batch"  # the marker's command in a batch folder (tlem.output.batch.make_batch_folder): filled in, not replaced
STALE_AFTER_S = 24 * 3600.0  # a temporary older than this is a leftover whatever its marker says
COMMAND_LINE: list[str] = []  # the command line being run (set by tlem.cli.main), recorded in the marker
_FORCED: set[Path] = set()  # destinations --force allowed to replace (prepare_output)
_TEMPORARY = re.compile(r"\.(?P<name>.+)\.(?P<kind>[a-z0-9_]{8}|old-\d+|probe-[a-z0-9_]{8}|lock)")  # mkdtemp's 8
_LOCKS: dict[Path, Path] = {}  # destination -> the lock file ``.OUT.lock`` this process holds (prepare_output)
_SEEN: dict[Path, tuple | None] = {}  # destination -> its state when this process checked it (another run's write?)
# write errors of the device, turned into one line: a full disk, a quota, a read-only or failing device
DEVICE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EIO, errno.EFBIG}


def _absolute(path) -> Path:
    """An absolute path without resolving the last component's symlink (``--out .`` -> the current folder)."""
    path = Path(os.path.abspath(os.fspath(path)))
    return path.parent.resolve() / path.name if path.name else path


def is_tlem_result(folder: Path) -> bool:
    return (Path(folder) / MARKER).is_file()


def _marker(folder: Path) -> dict:
    try:
        info = json.loads((Path(folder) / MARKER).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def _listing(folder: Path) -> list[str]:
    """Every file and folder under ``folder`` (relative, "/"-separated, sorted), the marker left out."""
    found = []
    for root, dirs, files in os.walk(folder):
        for name in (*dirs, *files):
            relative = Path(root, name).relative_to(folder).as_posix()
            if relative != MARKER:
                found.append(relative)
    return sorted(found)


def _litter(name: str) -> bool:
    """Files a file browser leaves in any folder it shows (Finder, Explorer): no one's work."""
    return name in (".DS_Store", "Thumbs.db", "desktop.ini") or name.startswith("._")


def is_batch_folder(folder) -> bool:
    """Whether ``folder`` is a ``tlem batch`` folder: its trials' result folders, the report and cohort/ (and
    whatever a user put beside them: its marker lists no files). Batches write into it; nothing replaces it whole
    without --force."""
    return _marker(folder).get("command") == BATCH


def foreign_files(folder) -> list[str]:
    """What a previous tlem result holds that its run did not write (a user's notes put into it), from the list
    of written files its marker keeps; a folder is named once, not its content. [] for a marker without the
    list (written by a tlem older than this rule, or a batch folder: :func:`is_batch_folder`)."""
    written = _marker(folder).get("files")
    if not isinstance(written, list):
        return []
    written = set(written)
    foreign = []
    for root, dirs, files in os.walk(folder):
        relative = Path(root).relative_to(folder)
        for name in list(dirs):
            path = (relative / name).as_posix()
            if path not in written:
                foreign.append(path + "/")
                dirs.remove(name)
        foreign.extend(
            p
            for p, name in (((relative / name).as_posix(), name) for name in files)
            if p not in written and p != MARKER and not _litter(name)
        )
    return sorted(foreign)


def _refusal(out: Path, *, batch: bool = False, option: str = "--out") -> str | None:
    """Why the existing folder ``out`` may not be written without --force (None: it may). A batch (``batch``) fills
    an empty folder or a batch folder; any other command replaces an empty folder, or a previous result (not a
    batch's) holding only what its run wrote."""
    if not any(out.iterdir()):
        return None
    instead = f"choose another {option}, or add --force to replace the folder and everything in it"
    if is_batch_folder(out):
        if batch:
            return None
        return (
            "is a `tlem batch` folder (its trials' results, batch_report.csv, cohort/), which only `tlem batch` "
            f"writes into: nothing was written; {instead}"
        )
    if not is_tlem_result(out):
        return f"exists and is not a tlem result (no {MARKER} in it): nothing was written; {instead}"
    if batch:
        return (
            f"is the result of {_writer(_marker(out))}, not a batch folder, and a batch would mix its trials "
            f"into it: nothing was written; {instead}"
        )
    foreign = foreign_files(out)
    if foreign:
        shown = ", ".join(foreign[:3]) + (f" and {len(foreign) - 3} more" if len(foreign) > 3 else "")
        return (
            f"is a previous tlem result, but holds files its run did not write ({shown}), which replacing it "
            f"would delete: nothing was written; move them out, choose another {option}, or add --force to "
            "replace the folder and everything in it"
        )
    return None


def _replaceable(out: Path) -> bool:
    if not out.exists():
        return True
    return out.is_dir() and (out in _FORCED or _refusal(out) is None)


def forced(out) -> bool:
    """Whether ``prepare_output(out, force=True)`` allowed replacing the folder ``out`` (it is to go)."""
    return _absolute(out) in _FORCED


def clear_forced(out) -> None:
    """For a writer that fills a folder in place (a batch) instead of moving a complete one in (:func:`atomic_folder`):
    the folder that --force allowed replacing (:func:`forced`) removed now, nothing otherwise (a symlink: the link,
    not the folder it points to)."""
    out = _absolute(out)
    if out not in _FORCED:
        return
    _FORCED.discard(out)
    if out.is_symlink():
        out.unlink()
    elif out.is_dir():
        old = out.parent / f".{out.name}.old-{os.getpid()}"
        shutil.rmtree(old, ignore_errors=True)
        os.replace(out, old)  # gone at once from --out, then deleted
        shutil.rmtree(old, ignore_errors=True)


def _state(out: Path) -> tuple | None:
    """What ``out`` is now (None: absent): its inode and marker, to notice another run replacing it meanwhile."""
    try:
        return (out.stat().st_ino, (out / MARKER).read_bytes() if (out / MARKER).is_file() else b"")
    except OSError:
        return None


def _writer(info: dict) -> str:
    """The writer named from a marker: a backquoted command, its pid and time."""
    when = f", {info['created']}" if info.get("created") else ""
    return f"`{info.get('command') or 'tlem'}` (pid {info.get('pid', '?')}{when})"


def _live_temporaries(out: Path) -> list[dict]:
    """Markers of the temporaries beside ``out`` of other processes that still run on this host (writing now)."""
    live = []
    try:
        entries = list(out.parent.iterdir())
    except OSError:
        return live
    for entry in entries:
        match = _TEMPORARY.fullmatch(entry.name)
        if not match or match["name"] != out.name or match["kind"].startswith("probe-") or entry.is_symlink():
            continue
        info = _marker(entry)
        pid = info.get("pid")
        if isinstance(pid, int) and pid != os.getpid() and info.get("host") == socket.gethostname() and _alive(pid):
            live.append(info)
    return live


def describe_temporary(path) -> str | None:
    """A sentence for a folder that is a tlem temporary (``.OUT.xxxxxxxx``), None for any other folder: an
    interrupted run's (its process no longer runs) or a run still writing."""
    path = Path(path)
    match = _TEMPORARY.fullmatch(path.name)
    info = _marker(path) if match and path.is_dir() else {}
    if not info:
        return None
    pid = info.get("pid")
    if isinstance(pid, int) and info.get("host") == socket.gethostname() and _alive(pid) and pid != os.getpid():
        return (
            f"the temporary folder of a run still writing {path.parent / match['name']} ({_writer(info)}): "
            "wait for it to finish and use that folder"
        )
    return (
        f"the temporary folder of an interrupted run ({_writer(info)}; its process no longer runs): its "
        f"results are incomplete; rerun it (the next run to {match['name']} removes this folder)"
    )


def _inside(path: Path, folder: Path) -> bool:
    try:
        return path == folder or path.resolve().is_relative_to(folder.resolve())
    except OSError:
        return False


def prepare_output(out, *, force: bool = False, inputs=(), option: str = "--out", batch: bool = False) -> Path:
    """Check that ``out`` may be written, before the computation; returns it (absolute).

    Refused, each with one line naming the folder: a file of that name; a folder holding the current
    folder; an existing folder that is neither empty nor a tlem result, a previous result holding files its
    run did not write, or a batch folder (each unless ``force``); any of ``inputs`` (files or folders the run
    reads) inside it (even with ``force``); a parent that cannot be written. ``batch``: ``out`` is a batch's,
    filled in rather than replaced: a batch folder is used, another command's result refused (unless
    ``force``; :func:`clear_forced` then removes it). Leftover temporaries of killed runs beside ``out`` are
    removed.
    """
    given, out = Path(out), _absolute(out)  # messages name the folder as the user gave it
    _FORCED.discard(out)  # allowed by this call's force only (not by an earlier command's in this process)
    if out.exists() and not out.is_dir():
        raise TlemError(f"exists and is not a folder ({option} names the folder to write)", given)
    try:
        here = Path.cwd()
    except OSError:  # the current folder was deleted: nothing of it can be replaced
        here = None
    if not out.name or (here is not None and _inside(here, out)):
        raise TlemError(
            f"{option} is the current folder or holds it; give a new folder's name, e.g. {option} results", given
        )
    for source in inputs:
        if source is not None and os.path.exists(source) and _inside(_absolute(source), out):
            raise TlemError(
                f"an input of this run is inside the output folder {given}, which would be replaced; "
                f"choose another {option} (--force does not override this)",
                source,
            )
    busy = _live_temporaries(out)  # a run writing now (its lock is checked below, once the parent is known writable)
    if busy:
        raise TlemError(
            f"another tlem run is writing this folder now ({_writer(busy[0])}): nothing was written; "
            f"wait for it, or choose another {option}",
            given,
        )
    refusal = _refusal(out, batch=batch, option=option) if out.exists() else None
    if refusal is not None:
        if not force:
            raise TlemError(refusal, given)
        _FORCED.add(out)
    parent = out.parent
    existing = parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise TlemError("is not a folder: the output folder cannot be made in it", existing)
    try:  # tried, not guessed from the mode bits (ACLs, read-only mounts); missing parents are made when writing
        os.rmdir(tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=existing))
    except OSError as error:
        raise TlemError(f"cannot write the output folder here ({error.strerror or error})", existing) from None
    if parent.is_dir():  # a parent still to be made has no other run in it to wait for (the commit check stays)
        _take_lock(out, given, option)
    remove_leftovers(out)
    _SEEN[out] = _state(out)
    return out


def _lock_stale(held: dict, lock: Path) -> bool:
    """Whether a lock file no longer stands for a running process: its process is gone (this host), it is older
    than :data:`STALE_AFTER_S`, or it is unreadable and older than 10 s (not one being written now)."""
    try:
        age = time.time() - lock.stat().st_mtime
    except OSError:
        return True
    if age > STALE_AFTER_S:
        return True
    if not isinstance(held.get("pid"), int):
        return age > 10.0
    return held.get("host") == socket.gethostname() and not _alive(held["pid"])


def _take_lock(out: Path, given: Path, option: str) -> None:
    """Hold ``.OUT.lock`` beside ``out`` for this run (created exclusively, so of two runs started together one
    gets it); another live run's lock is refused in one line, a dead run's replaced. Released when the folder is
    written or the command ends (:func:`release_lock`)."""
    lock = out.parent / f".{out.name}.lock"
    if _LOCKS.get(out) == lock and lock.exists():
        return
    for attempt in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666 & ~current_umask())
        except FileExistsError:
            held = _marker_file(lock)
            if held.get("pid") == os.getpid() and held.get("host") == socket.gethostname():
                _LOCKS[out] = lock
                return
            if attempt == 0 and _lock_stale(held, lock):
                lock.unlink(missing_ok=True)
                continue
            where = "" if held.get("host") in (None, socket.gethostname()) else f" on {held['host']}"
            raise TlemError(
                f"another tlem run is writing this folder now ({_writer(held)}{where}): nothing was "
                f"written; wait for it, or choose another {option} (if that run no longer runs, delete "
                f"{lock})",
                given,
            ) from None
        except OSError as error:
            raise TlemError(f"cannot write the output folder here ({error.strerror or error})", out.parent) from None
        command = shlex.join(["tlem", *COMMAND_LINE] if COMMAND_LINE else [Path(sys.argv[0]).name, *sys.argv[1:]])
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(
                {
                    "pid": os.getpid(),
                    "host": socket.gethostname(),
                    "command": command,
                    "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                },
                fh,
            )
        if not _LOCKS:
            atexit.register(release_locks)
        _LOCKS[out] = lock
        return


def _marker_file(path: Path) -> dict:
    try:
        info = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def release_lock(out) -> None:
    """Give up the lock this process holds on ``out`` (nothing when it holds none)."""
    lock = _LOCKS.pop(_absolute(out), None)
    if lock is not None and _marker_file(lock).get("pid") == os.getpid():
        lock.unlink(missing_ok=True)


def release_locks() -> None:
    """Give up every lock of this process (the command line does it when a command ends, atexit too)."""
    for out in list(_LOCKS):
        release_lock(out)


def replacing(out) -> str | None:
    """A line saying which previous result writing ``out`` replaces (None when there is none)."""
    out = _absolute(out)
    if not out.is_dir() or not is_tlem_result(out):
        return None
    if is_batch_folder(out):  # only with --force
        return f"replacing the batch folder {out} and everything in it (written by {_writer(_marker(out))})"
    return f"replacing the previous result in {out} (written by {_writer(_marker(out))})"


PNG_SOFTWARE = f"tlem {tlem.__version__}"  # the PNG text chunk "Software" of tlem's pictures (savefig metadata)


def is_tlem_file(path) -> bool:
    """Whether a file was written by tlem: a PNG whose "Software" text says tlem, the viewer's page, or a
    table whose first line starts ``# tlem`` (the moment-arm CSV)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError:
        return False
    if head.startswith(b"\x89PNG"):
        return b"tEXtSoftware\x00tlem " in head
    return b"<title>tlem viewer</title>" in head[:400] or head.startswith(b"# tlem ")


def prepare_output_file(path, *, force: bool = False, option: str = "--out") -> Path:
    """Check that one output file (``tlem moment-arms``, ``render``, ``view --html``) may be written, before the
    computation: a file tlem wrote is replaced, any other only with ``force``; a folder of that name, or a
    folder that cannot be written, is refused. Returns the path."""
    path = Path(path)
    if path.is_dir():
        raise TlemError(f"is a folder; {option} names the file to write", path)
    if path.exists() and not force and not is_tlem_file(path):
        raise TlemError(
            f"exists and was not written by tlem: nothing was written; choose another {option}, or add "
            "--force to replace it",
            path,
        )
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise TlemError("the folder does not exist", folder)
    try:
        os.rmdir(tempfile.mkdtemp(prefix=f".{path.name}.probe-", dir=folder))
    except OSError as error:
        raise TlemError(f"cannot write here ({error.strerror or error})", folder) from None
    return path


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_leftovers(out) -> list[Path]:
    """Remove the temporaries of killed runs beside ``out``: ``.OUT.xxxxxxxx`` and ``.OUT.old-PID`` folders
    holding the marker of a process that no longer runs on this host, or whose marker is older than
    :data:`STALE_AFTER_S`. Returns what was removed."""
    out = _absolute(out)
    removed = []
    try:
        entries = list(out.parent.iterdir())
    except OSError:
        return removed
    for entry in entries:
        match = _TEMPORARY.fullmatch(entry.name)
        if not match or match["name"] != out.name or entry.is_symlink():
            continue
        if match["kind"] == "lock":  # a run's lock: removed when its process is gone (or it is a day old)
            if entry.is_file() and _lock_stale(_marker_file(entry), entry):
                entry.unlink(missing_ok=True)
                removed.append(entry)
            continue
        if not entry.is_dir():
            continue
        if match["kind"].startswith("probe-"):  # prepare_output's write test, killed before it removed it
            try:
                entry.rmdir()  # only if empty
                removed.append(entry)
            except OSError:
                pass
            continue
        try:
            marker = entry / MARKER
            info = json.loads(marker.read_text(encoding="utf-8"))
            age = time.time() - marker.stat().st_mtime
        except (OSError, ValueError):
            continue  # not a tlem temporary (or not yet one): left alone
        mine = info.get("host") == socket.gethostname() and isinstance(info.get("pid"), int)
        if age > STALE_AFTER_S or (mine and not _alive(info["pid"])):
            shutil.rmtree(entry, ignore_errors=True)
            removed.append(entry)
    return removed


def _follow_umask(folder: Path) -> None:
    """Give ``folder`` and everything in it the modes a plain ``mkdir``/``open`` would have given."""
    mask = current_umask()
    os.chmod(folder, 0o777 & ~mask)
    for root, dirs, files in os.walk(folder):
        for d in dirs:
            p = os.path.join(root, d)
            if not os.path.islink(p):
                os.chmod(p, 0o777 & ~mask)
        for f in files:
            p = os.path.join(root, f)
            if not os.path.islink(p):
                executable = os.stat(p).st_mode & stat.S_IXUSR
                os.chmod(p, (0o777 if executable else 0o666) & ~mask)


def _write_marker(folder: Path, files: list[str] | None = None) -> None:
    """The marker; ``files``: what the run wrote (kept when complete: anything else in it later is a user's)."""
    info = _marker(folder)
    if not info:
        command = shlex.join(["tlem", *COMMAND_LINE] if COMMAND_LINE else [Path(sys.argv[0]).name, *sys.argv[1:]])
        info = {
            "tlem_version": tlem.__version__,
            "command": command,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
    if files is not None:
        info["files"] = files
    (folder / MARKER).write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")


def _device_error(error: OSError, out: Path) -> TlemError:
    where = f" writing {Path(error.filename).name}" if getattr(error, "filename", None) else ""
    return TlemError(
        f"the results could not be written ({error.strerror or error}{where}): nothing was written "
        "and the temporary folder is removed; free some space or choose another --out",
        out,
    )


@contextmanager
def atomic_folder(out):
    """Yield a temporary folder; on success it becomes ``out`` (replacing an old result), on error it is removed.

    ``out`` must not exist, or be empty, or be a tlem result, or have been allowed by
    ``prepare_output(out, force=True)``; anything else is refused before anything is written.
    """
    out = _absolute(out)
    if out.exists() and not out.is_dir():
        raise TlemError("exists and is not a folder", out)
    if not _replaceable(out):
        raise TlemError(_refusal(out) or "cannot be replaced", out)
    seen = _SEEN.pop(out) if out in _SEEN else _state(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as error:
        if error.errno in DEVICE_ERRORS:
            raise _device_error(error, out) from None
        raise
    old = None
    try:
        _write_marker(tmp)
        yield tmp
        _write_marker(tmp, _listing(tmp))
        _follow_umask(tmp)
        if _state(out) != seen:  # another run wrote it while this one computed: neither silently replaces the other
            info = _marker(out)
            raise TlemError(
                f"was written by another run while this one ran ({_writer(info) if info else 'not tlem'}): "
                "this run's results were not written, that run's are kept; rerun with another --out",
                out,
            )
        if out.exists() or out.is_symlink():
            old = out.parent / f".{out.name}.old-{os.getpid()}"
            if old.is_symlink():
                old.unlink()
            elif old.exists():
                shutil.rmtree(old)
            os.replace(out, old)
        os.replace(tmp, out)
        _FORCED.discard(out)
        if old is not None:
            if old.is_symlink():  # --force over a symlink replaced the link, not the folder it points to
                old.unlink()
            else:
                shutil.rmtree(old, ignore_errors=True)
    except OSError as error:
        _undo(tmp, old, out)
        if error.errno in DEVICE_ERRORS:
            raise _device_error(error, out) from None
        raise
    except BaseException:
        _undo(tmp, old, out)
        raise
    finally:
        release_lock(out)


def _undo(tmp: Path, old: Path | None, out: Path) -> None:
    """After a failure: the temporary removed, and the previous result put back if it was moved aside already."""
    shutil.rmtree(tmp, ignore_errors=True)
    if old is not None and (old.exists() or old.is_symlink()) and not (out.exists() or out.is_symlink()):
        os.replace(old, out)
