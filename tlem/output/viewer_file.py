"""The viewer file: what ``tlem view RESULTS_DIR`` reads from a gait run (``viewer.npz``).

:class:`ViewerResults` is the minimum the viewer (:mod:`tlem.viewer`) needs from a run;
:func:`save_results` writes it as ``viewer.npz`` in a results folder and :func:`load_results`
reads it back. Plain numpy arrays only (no pickles), so the file opens without tlem too.
"""

from __future__ import annotations

import io
import json
import math
import tokenize
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tlem.errors import TlemError
from tlem.output.folders import describe_temporary

NOT_A_VIEWER_FILE = "not a tlem viewer file (damaged or truncated; rerun the run to write it again)"


@dataclass
class ViewerResults:
    """What the viewer needs from a gait run (all arrays over n frames; SI units, model world).

    Attributes
    ----------
    time: (n,) s.
    q: (n, 22) Pinocchio configurations (the model's ``configuration`` method makes one from
        OpenSim-style coordinates).
    element_names: names of the columns of ``activations`` (e.g. ``gluteus_medius_anterior_3_r``).
    activations: (n, n_elements) in 0..1, or None (muscles drawn in plain red).
    ground_reactions: per foot (``"r"``, ``"l"``) a dict with ``force`` (n, 3) N, the force the
        ground exerts on the foot, and ``cop`` (n, 3) m, the centre of pressure; world frame. Frames
        without contact have a zero force. Optional ``predicted`` (n,) bool: frames where the reaction was
        predicted from the motion (drawn in another colour).
    contact_forces: per joint and side (``"hip_r"``, ``"knee_l"``, ...) (n, 3) N: the force the
        proximal segment exerts on the distal one, in the distal segment's frame (femur for the hip,
        tibia for the knee; DESIGN §3). Drawn with its tip at the joint centre.
    body_weight: N, for the labels (%BW); optional.
    cycles: per side (``"r"``, ``"l"``) the gait cycles of the run, each a dict with ``start_s``, ``end_s``
        (the next strike) and ``foot_off_s`` (or None), as ``summary.json``'s ``trial.cycles``; for the
        viewer's % of gait cycle. Read from ``summary.json`` beside ``viewer.npz`` (not written to it).
    info: free-form notes (not written to the file).
    """

    time: np.ndarray
    q: np.ndarray
    element_names: tuple[str, ...] = ()
    activations: np.ndarray | None = None
    ground_reactions: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    contact_forces: dict[str, np.ndarray] = field(default_factory=dict)
    body_weight: float | None = None
    cycles: dict[str, list[dict]] = field(default_factory=dict)
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        self.time = np.asarray(self.time, float)
        self.q = np.asarray(self.q, float)
        n = len(self.time)
        if self.time.ndim != 1 or n < 1:
            raise TlemError("results: time must be a non-empty 1-D array (s)")
        if n > 1 and np.any(np.diff(self.time) <= 0):
            raise TlemError("results: time must increase strictly")
        if self.q.shape != (n, 22):
            raise TlemError(f"results: q must have shape ({n}, 22), got {self.q.shape}")
        if self.activations is not None:
            self.activations = np.asarray(self.activations, float)
            self.element_names = tuple(self.element_names)
            if self.activations.shape != (n, len(self.element_names)):
                raise TlemError(
                    f"results: activations must have shape ({n}, {len(self.element_names)}) "
                    f"(frames x element names), got {self.activations.shape}"
                )
        for side, grf in self.ground_reactions.items():
            for key in ("force", "cop"):
                if np.shape(grf.get(key)) != (n, 3):
                    raise TlemError(f"results: ground_reactions[{side!r}][{key!r}] must have shape ({n}, 3)")
        for name, f in self.contact_forces.items():
            if np.shape(f) != (n, 3):
                raise TlemError(f"results: contact_forces[{name!r}] must have shape ({n}, 3)")


def save_results(path, results: ViewerResults) -> Path:
    """Write ``results`` as ``viewer.npz`` in folder ``path`` (created); returns the file."""
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    arrays = {"time": results.time, "q": results.q}
    if results.activations is not None:
        arrays["activations"] = results.activations
        arrays["element_names"] = np.array(results.element_names)
    for side, grf in results.ground_reactions.items():
        arrays[f"grf_force_{side}"] = grf["force"]
        arrays[f"grf_cop_{side}"] = grf["cop"]
        if grf.get("predicted") is not None:
            arrays[f"grf_predicted_{side}"] = np.asarray(grf["predicted"], bool)
    for name, f in results.contact_forces.items():
        arrays[f"contact_{name}"] = f
    if results.body_weight is not None:
        arrays["body_weight"] = np.array(results.body_weight)
    out = folder / "viewer.npz"
    np.savez_compressed(out, **arrays)
    return out


def load_results(path) -> ViewerResults:
    """Read :class:`ViewerResults` from a results folder (its ``viewer.npz``) or an ``.npz`` file.

    Keys: ``time`` (n,) s; ``q`` (n, 22); optional ``activations`` (n, m) with ``element_names``
    (m,); ``grf_force_<side>``, ``grf_cop_<side>`` (n, 3) N, m, world; ``contact_<joint>_<side>``
    (n, 3) N in the distal segment frame; ``body_weight`` N. The gait cycles come from ``summary.json``
    beside the file (:func:`read_cycles`; none without it).
    """
    path = Path(path)
    file = path / "viewer.npz" if path.is_dir() else path
    if not path.exists():
        raise TlemError("no such file or folder", path)
    if not file.exists():
        if path.is_dir() and (path / "model.json").exists():  # a `tlem scale` folder: a model, not a run
            raise TlemError(
                f"this is a scaled model's folder, not a gait run's: show it with `tlem view --model {path}`", path
            )
        temporary = describe_temporary(path) if path.is_dir() else None
        if temporary:  # a `.OUT.xxxxxxxx` folder: a killed run's (or one still writing), not a result
            raise TlemError(temporary, path)
        raise TlemError(
            "no viewer results here: expected a results folder with viewer.npz "
            "(time, q, activations, ground reactions; see tlem.output.viewer_file.load_results)",
            file,
        )
    data = _read_arrays(file)
    for key in ("time", "q"):
        if key not in data:
            raise TlemError(f"viewer results lack {key!r}", file)
    grf = {}
    for side in ("r", "l"):
        if f"grf_force_{side}" in data:
            grf[side] = {"force": data[f"grf_force_{side}"], "cop": data.get(f"grf_cop_{side}")}
            if f"grf_predicted_{side}" in data:
                grf[side]["predicted"] = data[f"grf_predicted_{side}"]
    contact = {k[len("contact_") :]: v for k, v in data.items() if k.startswith("contact_")}
    cycles = read_cycles(file.parent / "summary.json")  # its errors name the summary
    try:
        return ViewerResults(
            time=data["time"],
            q=data["q"],
            element_names=tuple(str(s) for s in data["element_names"]) if "element_names" in data else (),
            activations=data.get("activations"),
            ground_reactions=grf,
            contact_forces=contact,
            body_weight=float(data["body_weight"]) if "body_weight" in data else None,
            cycles=cycles,
        )
    except TlemError as error:
        raise TlemError(error.message, file) from None
    except (TypeError, ValueError):  # arrays of another kind (text, several values for the body weight)
        raise TlemError(NOT_A_VIEWER_FILE, file) from None


# what a file that numpy cannot read as an .npz of plain arrays raises, by where it breaks: the zip's directory or a
# member's compressed data (BadZipFile, zlib.error, EOFError, NotImplementedError for an unknown compression method,
# OSError), the .npy header (ValueError, tokenize.TokenError, SyntaxError), no zip at all (ValueError: "pickled data")
_UNREADABLE = (
    zipfile.BadZipFile,
    zlib.error,
    EOFError,
    NotImplementedError,
    OSError,
    ValueError,
    tokenize.TokenError,
    SyntaxError,
)


def _read_arrays(file: Path) -> dict[str, np.ndarray]:
    """Every array of a ``viewer.npz``, read at once (numpy reads the members lazily): a file that is not one
    (empty, truncated, damaged, text, a folder's other file given as RESULTS_DIR) is one clear error naming it."""
    try:
        raw = file.read_bytes()
    except OSError as error:
        raise TlemError(f"cannot read the viewer results: {error.strerror or error}", file) from None
    try:
        data = np.load(io.BytesIO(raw), allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):  # a plain .npy: one array, not a run's
            raise TlemError(NOT_A_VIEWER_FILE, file)
        with data:
            return {k: data[k] for k in data.files}
    except _UNREADABLE:
        raise TlemError(NOT_A_VIEWER_FILE, file) from None


def read_cycles(summary) -> dict[str, list[dict]]:
    """The gait cycles per side of a run's ``summary.json`` (``trial.cycles``: ``start_s``, ``end_s``,
    ``foot_off_s``); ``{}`` when there is no such file. A summary that is not a run's is one clear error."""
    summary = Path(summary)
    if not summary.exists():
        return {}
    try:
        cycles = json.loads(summary.read_text(encoding="utf-8")).get("trial", {}).get("cycles", {})
        out = {}
        for side, items in cycles.items():
            rows = []
            for c in items:
                start, end = float(c["start_s"]), float(c["end_s"])
                off = None if c.get("foot_off_s") is None else float(c["foot_off_s"])
                if not (math.isfinite(start) and math.isfinite(end) and end > start):
                    raise ValueError(f"cycle {start}-{end} s")
                rows.append({"start_s": start, "end_s": end, "foot_off_s": off})
            out[str(side)] = rows
    except (OSError, ValueError, TypeError, KeyError, AttributeError) as error:
        raise TlemError(f"cannot read the gait cycles (trial.cycles) of the summary: {error}", summary) from None
    return out
