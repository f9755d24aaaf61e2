"""OpenSim files: ``.trc`` markers, ``.mot``/``.sto`` tables (read and write), ExternalLoads ``.xml``.

OpenSim's lab frame is y up, its tables are in SI (N, m, N·m; angles in degrees when the header
says ``inDegrees=yes``). Ground reactions in a ``.mot`` are mapped to feet by an ExternalLoads
``.xml`` (``force_identifier``, ``point_identifier``, ``torque_identifier`` and ``applied_to_body``
per ExternalForce), or, without one, by the usual column names ``<prefix>force_v[xyz]``,
``<prefix>force_p[xyz]``, ``<prefix>torque_[xyz]``, whose prefix may name the side
(``r_``, ``l_``, ``right_``, ``R_``, ``ground_force_r_``, ...).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tlem.errors import TlemError
from tlem.io import units
from tlem.io.files import write_chunks_atomic
from tlem.io.trial import ForcePlate, Markers, Trial, cop_and_free_moment, unique_columns, unique_marker_columns

COP_THRESHOLD_N = 20.0  # same project default as tlem.io.c3d


def read_text(path: Path) -> str:
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise TlemError("no such file", path) from None
    except OSError as error:
        raise TlemError(f"cannot read the file: {error.strerror or error}", path) from None
    if not raw.strip():
        raise TlemError("the file is empty", path)
    utf16 = _utf16(raw)
    if utf16:  # Windows tools ("Unicode" in Notepad or Excel) write UTF-16: text, not binary content
        try:
            return raw.decode(utf16)
        except UnicodeDecodeError:
            raise TlemError(f"the file looks {utf16.upper()} text but does not decode as it", path) from None
    if b"\x00" in raw[:4096]:
        raise TlemError("not a text file (binary content)", path)
    return raw.decode("utf-8-sig", errors="replace")  # -sig: a byte-order mark (Excel, Windows tools) is not text


def _utf16(raw: bytes) -> str | None:
    """ "utf-16" (with its byte-order mark), "utf-16-le"/"-be" (ASCII text with every other byte 0), or None."""
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        return "utf-16"
    head = raw[:4096]
    if len(head) >= 8 and len(head) % 2 == 0:
        even, odd = head[0::2], head[1::2]
        if not odd.strip(b"\x00") and even.count(0) == 0:
            return "utf-16-le"
        if not even.strip(b"\x00") and odd.count(0) == 0:
            return "utf-16-be"
    return None


def _floats(
    rows: list[list[str]],
    width: int,
    path: Path,
    first_line: int,
    line_numbers: list[int] | None = None,
    exact: bool = False,
) -> np.ndarray:
    """Parse rows of strings into an (n, width) float array; empty fields are NaN. ``line_numbers``: each row's
    line in the file (1-based; default ``first_line + i``); ``exact``: a row must have ``width`` fields."""
    out = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        line = line_numbers[i] if line_numbers is not None else first_line + i
        if len(row) > width:
            row = row[:width] if all(not x.strip() for x in row[width:]) else row
            if len(row) > width:
                raise TlemError(f"line {line}: {len(row)} fields, the header names {width}", path)
        if exact and len(row) != width:
            raise TlemError(
                f"line {line}: {len(row)} fields, the header names {width} (with fields separated by "
                "spaces a missing marker cannot be told from the next; write the file with tabs)",
                path,
            )
        try:
            vals = [float(x) if x.strip() else np.nan for x in row]
        except ValueError:
            bad = next(x for x in row if x.strip() and not _is_float(x))
            raise TlemError(f"line {line}: {bad.strip()[:30]!r} is not a number", path) from None
        out[i, : len(vals)] = vals
    return out


def _is_float(x: str) -> bool:
    try:
        float(x)
    except ValueError:
        return False
    return True


def time_base(time: np.ndarray, rate: float | None, path: Path) -> np.ndarray:
    """Check a time column (and a declared rate); return the time base (s)."""
    if time.size == 0:
        raise TlemError("no data rows", path)
    if not np.all(np.isfinite(time)):
        raise TlemError("the time column has missing values", path)
    if time.size > 1 and not np.all(np.diff(time) > 0):
        raise TlemError("the time column does not increase monotonically", path)
    if rate is None:
        return time
    if not rate > 0:
        raise TlemError(f"the declared rate {rate:g} Hz is not positive", path)
    expected = time[0] + np.arange(time.size) / rate
    if np.max(np.abs(time - expected)) > 0.5 / rate:
        step = float(np.median(np.diff(time))) if time.size > 1 else float("nan")
        raise TlemError(
            f"inconsistent rates: the header says {rate:g} Hz, the time column steps {step:g} s ({1 / step:.4g} Hz)",
            path,
        )
    return expected  # the time column is often rounded (0.017 s for 60 Hz)


# --------------------------------------------------------------------------- TRC
def read_trc(path: str | Path) -> Trial:
    """Read an OpenSim/Motion Analysis ``.trc`` marker file.

    Returns a lab-frame :class:`Trial` with markers in m (NaN where a field is empty) on the time
    base implied by ``DataRate`` (checked against the time column).
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    if len(lines) < 5 or not lines[0].startswith("PathFileType"):
        raise TlemError("not a TRC file (the first line should start with 'PathFileType')", path)
    # the format separates fields by tabs; a file written with spaces (an editor, a script) is read the same when
    # its header has no tab, every field then being one word (names with spaces are not possible then)
    spaced = "\t" not in lines[1] and "\t" not in lines[2]

    def split(line: str) -> list[str]:
        return line.split() if spaced else line.split("\t")

    keys = split(lines[1])
    vals = split(lines[2])
    info = {k.strip(): v.strip() for k, v in zip(keys, vals, strict=False)}
    for need in ("DataRate", "NumFrames", "NumMarkers", "Units"):
        if need not in info or not info[need]:
            raise TlemError(f"the TRC header has no {need}", path)
    scale = units.length_factor(info["Units"], path)
    try:
        rate = float(info["DataRate"])
        nmark = int(float(info["NumMarkers"]))
        nframes = int(float(info["NumFrames"]))
    except (ValueError, OverflowError):  # OverflowError: a count of "inf"
        raise TlemError("the TRC header's DataRate/NumFrames/NumMarkers are not numbers", path) from None
    names = [x.strip() for x in split(lines[3])[2:] if x.strip()]
    if nmark <= 0 or not names:
        raise TlemError("the TRC file has no markers", path)
    if len(names) != nmark:
        raise TlemError(f"the header says {nmark} markers, the label line names {len(names)}", path)
    numbered = [(k + 1, ln) for k, ln in enumerate(lines) if k >= 5 and ln.strip()]  # lines count from 1
    rows = [split(ln) for _, ln in numbered]
    if not rows:
        raise TlemError("the TRC file has no data rows", path)
    width = 2 + 3 * nmark
    if not spaced:
        _check_row_widths(rows, width, nmark, path, [k for k, _ in numbered])
    data = _floats(rows, width, path, 6, [k for k, _ in numbered], exact=spaced)
    if data.shape[0] != nframes:
        raise TlemError(
            f"truncated or inconsistent TRC file: the header says {nframes} frames, the file has {data.shape[0]} rows",
            path,
        )
    time = time_base(data[:, 1], rate, path)
    pos = data[:, 2:].reshape(len(time), nmark, 3) * scale
    if not np.isfinite(pos).any():
        raise TlemError("every marker is missing in every frame", path)
    names, pos, warnings = unique_marker_columns(names, pos, path)
    meta = {"format": "trc", "units_in_file": info["Units"], "rate_Hz": rate, "vertical_convention": "y (OpenSim)"}
    return Trial(sources=(path,), markers=Markers(tuple(names), time, pos), metadata=meta, warnings=tuple(warnings))


def _check_row_widths(rows: list[list[str]], width: int, nmark: int, path: Path, line_numbers: list[int]) -> None:
    """A tab-separated data row holds Frame#, Time and three fields per marker, then perhaps empty fields (a trailing
    tab, as OpenSim and most tools write). Shorter is read (the trailing markers blank) only when it ends after a
    whole marker: a row ending inside one has lost or gained a field on the way, and every marker after that field
    has its coordinates shifted by one (an x read as a y), which no later check sees: a trial with one field dropped
    from every row was inspected as whole and its run failed far later, finding no floor. A last marker with only
    some of its fields is refused with it (it cannot be told from a shifted row)."""
    for row, line in zip(rows, line_numbers, strict=True):
        n = len(row)
        while n and not row[n - 1].strip():
            n -= 1
        if n < width and (n - 2) % 3:
            raise TlemError(
                f"line {line}: {n} fields up to its last value, which ends inside a marker (the header's {nmark} "
                f"markers take 2 + 3 x {nmark} = {width}): a value is missing or one too many",
                path,
            )


# --------------------------------------------------------------------------- MOT / STO
@dataclass(frozen=True)
class StoTable:
    """An OpenSim table: ``header`` (key=value lines), column ``names`` (first is time) and
    ``data`` (n, k), as in the file (angles in degrees if ``header['inDegrees'] == 'yes'``)."""

    header: dict[str, str]
    names: tuple[str, ...]
    data: np.ndarray
    warnings: tuple[str, ...] = ()

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.names.index(name)]


def read_table(path: str | Path) -> StoTable:
    """Read a ``.mot`` or ``.sto`` file (header up to ``endheader``, then a tab-separated table)."""
    path = Path(path)
    lines = read_text(path).splitlines()
    try:
        end = next(i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    except StopIteration:
        raise TlemError("not an OpenSim table: no 'endheader' line", path) from None
    header: dict[str, str] = {}
    for ln in lines[:end]:
        if "=" in ln:
            k, v = ln.split("=", 1)
            header[k.strip()] = v.strip()
    body = [ln for ln in lines[end + 1 :] if ln.strip()]
    if not body:
        raise TlemError("the table has no column names", path)
    names = tuple(x.strip() for x in re.split(r"\t| {2,}", body[0].strip()) if x.strip())
    if not names or names[0].lower() != "time":
        raise TlemError(f"the first column must be 'time', not {names[0] if names else ''!r}", path)
    rows = [ln.strip().split() for ln in body[1:]]
    if not rows:
        raise TlemError("the table has no data rows", path)
    data = _floats(rows, len(names), path, end + 3)
    for key, n in (("nRows", data.shape[0]), ("nColumns", len(names))):
        if key in header:
            try:
                declared = int(header[key])
            except ValueError:
                raise TlemError(f"header {key}={header[key]!r} is not a number", path) from None
            if declared != n:
                raise TlemError(
                    f"truncated or inconsistent table: {key}={declared} in the header, {n} in the file", path
                )
    time_base(data[:, 0], None, path)
    names, data, warnings = unique_columns(names, data, path)
    return StoTable(header, names, data, tuple(warnings))


def write_table(
    path: str | Path,
    time: np.ndarray,
    columns: Mapping[str, np.ndarray] | Any,
    header_info: Mapping[str, Any] | None = None,
    *,
    in_degrees: bool = False,
    name: str | None = None,
) -> Path:
    """Write an OpenSim ``.sto``/``.mot`` table atomically (temporary file, then rename).

    Parameters
    ----------
    path:
        Destination; ``.mot`` and ``.sto`` share the format.
    time:
        (n,) s.
    columns:
        Mapping name → (n,) values, or a pandas DataFrame (its columns are used).
    header_info:
        Extra ``key=value`` header lines (units, signs, settings); written before ``endheader``.
    in_degrees:
        Value of the ``inDegrees`` header line.
    name:
        First header line (defaults to the file name).
    """
    path = Path(path)
    time = np.asarray(time, dtype=float).ravel()
    if hasattr(columns, "columns") and hasattr(columns, "to_numpy"):
        columns = {str(c): columns[c].to_numpy() for c in columns.columns}
    cols = {str(k): np.asarray(v, dtype=float).ravel() for k, v in dict(columns).items()}
    for k, v in cols.items():
        if v.shape != time.shape:
            raise TlemError(f"column {k!r} has {v.size} values for {time.size} times", path)
        if "\t" in k or "\n" in k:
            raise TlemError(f"column name {k!r} contains a tab or newline", path)
    lines = [
        name or path.name,
        "version=1",
        f"nRows={time.size}",
        f"nColumns={len(cols) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
    ]
    for k, v in (header_info or {}).items():
        text = f"{k}={v}".replace("\n", " ")
        lines.append(text)
    lines.append("endheader")
    lines.append("\t".join(["time", *cols]))
    values = [time, *cols.values()]
    row = "\t".join(["%.10g"] * len(values)) + "\n"  # the same digits as f"{x:.10g}" (one C formatting of each)

    def chunks():  # the header, then TABLE_CHUNK rows at a time: a long recording's table is never held whole as text
        yield "\n".join(lines) + "\n" + ("" if time.size else "\n")  # no rows: an empty line, as always
        for start in range(0, time.size, TABLE_CHUNK):
            part = np.column_stack([v[start : start + TABLE_CHUNK] for v in values])
            yield (row * len(part)) % tuple(part.ravel().tolist())

    write_chunks_atomic(path, chunks())
    return path


TABLE_CHUNK = 2000  # rows formatted at a time by write_table


write_sto = write_table
write_mot = write_table

#: How tlem's coordinates are defined, for the header of every table tlem writes on a model.
COORDINATE_CONVENTION = (
    "tlem's: OpenSim coordinate names, tlem's signs (flexion, adduction, internal rotation, "
    "knee flexion, dorsiflexion, inversion, lumbar extension positive; gait2392's knee_angle is "
    "negative in flexion), zero in the TLEM 2.0 neutral posture; they drive the .osim "
    "`tlem export-osim` writes of the model named here, not gait2392/Rajagopal"
)


def model_header(model: str, mass_kg: float, height_m: float, osim: str) -> dict[str, str]:
    """The header lines saying which model a table belongs to: ``model`` (its folder, or "generic TLEM
    2.0"), its mass and stature, the command that writes its OpenSim model (``osim``) and the coordinate
    convention (``coordinates_model=tlem``: what ``tlem run --coordinates`` recognises, see
    :func:`tlem.stages.coordinates_import.detect_model`). Plain ``key=value`` lines, which OpenSim's
    ``Storage`` and ``TimeSeriesTable`` read as metadata."""
    return {
        "model": str(model),
        "model_mass_kg": f"{float(mass_kg):g}",
        "model_height_m": f"{float(height_m):g}",
        "opensim_model": str(osim),
        "coordinates_model": "tlem",
        "coordinate_convention": COORDINATE_CONVENTION,
    }


# --------------------------------------------------------------------------- ExternalLoads
@dataclass(frozen=True)
class ExternalForceSpec:
    """One ExternalForce: ``force_id``, ``point_id``, ``torque_id`` column prefixes, the body it is
    applied to and the side derived from it, and the frames its force and point are expressed in."""

    name: str
    body: str
    side: str | None
    force_id: str
    point_id: str
    torque_id: str
    force_frame: str
    point_frame: str


def side_of(name: str) -> str | None:
    """'right'/'left' from a body name or column prefix (``calcn_r``, ``R_``, ``left_foot``), else None."""
    tokens = [t for t in re.split(r"[^a-z0-9]+", name.lower()) if t]
    if any(t in ("r", "right", "rt") for t in tokens) or re.search(r"(^|_)r\d*$", name.lower()):
        return "right"
    if any(t in ("l", "left", "lt") for t in tokens) or re.search(r"(^|_)l\d*$", name.lower()):
        return "left"
    return None


def read_external_loads(path: str | Path) -> tuple[list[ExternalForceSpec], Path | None]:
    """Parse an ExternalLoads ``.xml``; returns the ExternalForce specs and the ``datafile`` (or None)."""
    path = Path(path)
    text = read_text(path)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise TlemError(f"not a well-formed XML file ({error})", path) from None
    loads = root if root.tag == "ExternalLoads" else root.find(".//ExternalLoads")
    if loads is None:
        raise TlemError("no <ExternalLoads> element", path)
    specs = []
    for ef in loads.iter("ExternalForce"):

        def get(tag: str, default: str = "") -> str:
            el = ef.find(tag)
            return (el.text or "").strip() if el is not None and el.text else default

        if get("isDisabled", "false").lower() == "true":
            continue
        fid = get("force_identifier")
        if not fid:
            raise TlemError(f"ExternalForce {ef.get('name')!r} has no force_identifier", path)
        body = get("applied_to_body")
        specs.append(
            ExternalForceSpec(
                name=ef.get("name") or fid,
                body=body,
                side=side_of(body),
                force_id=fid,
                point_id=get("point_identifier"),
                torque_id=get("torque_identifier"),
                force_frame=get("force_expressed_in_body", "ground"),
                point_frame=get("point_expressed_in_body", "ground"),
            )
        )
    if not specs:
        raise TlemError("the ExternalLoads file defines no enabled ExternalForce", path)
    datafile = loads.find("datafile")
    df = Path(datafile.text.strip()) if datafile is not None and datafile.text and datafile.text.strip() else None
    if df is not None and not df.is_absolute():
        df = path.parent / df
    return specs, df


def specs_from_columns(names: tuple[str, ...]) -> list[ExternalForceSpec]:
    """ExternalForce specs guessed from the usual OpenSim column names (``...force_vx``)."""
    specs = []
    for col in names:
        m = re.fullmatch(r"(.*?)(force_v)x", col)
        if not m:
            continue
        prefix = m.group(1)
        fid = prefix + "force_v"
        if not all(fid + a in names for a in "yz"):
            continue
        pid = prefix + "force_p"
        tid = prefix + "torque_"
        specs.append(
            ExternalForceSpec(
                name=prefix.rstrip("_") or "ground",
                body="",
                side=side_of(prefix),
                force_id=fid,
                point_id=pid if pid + "x" in names else "",
                torque_id=tid if tid + "x" in names else "",
                force_frame="ground",
                point_frame="ground",
            )
        )
    return specs


def read_grf(
    path: str | Path, loads: str | Path | None = None, *, cop_threshold: float = COP_THRESHOLD_N
) -> tuple[list[ForcePlate], dict[str, Any]]:
    """Ground reactions from an OpenSim ``.mot`` as one :class:`ForcePlate` per ExternalForce.

    Parameters
    ----------
    path:
        The ``.mot``/``.sto`` with the ground-reaction columns (N, m, N·m, ground frame).
    loads:
        An ExternalLoads ``.xml`` mapping columns to feet; without it the usual column names are
        used (and the side is left to the markers if the names do not say it).
    cop_threshold:
        N; CoP and free moment are NaN where the vertical force is at or below it.

    Returns
    -------
    plates, metadata
    """
    path = Path(path)
    table = read_table(path)
    meta: dict[str, Any] = {"grf_file": str(path), "cop_threshold_N": cop_threshold, "warnings": list(table.warnings)}
    if loads is not None:
        specs, _ = read_external_loads(loads)
        meta["external_loads"] = str(loads)
        meta["mapping"] = "ExternalLoads .xml"
    else:
        specs = specs_from_columns(table.names)
        meta["mapping"] = "usual OpenSim column names"
        if not specs:
            raise TlemError("no ground-reaction columns (…force_vx/vy/vz) and no ExternalLoads .xml given", path)
    time = table.data[:, 0]
    if time.size > 2:
        even = np.linspace(time[0], time[-1], time.size)
        if np.max(np.abs(time - even)) < 0.5 * (time[-1] - time[0]) / (time.size - 1):
            time = even  # OpenSim rounds its time column (0.0017 s for 600 Hz)
    plates = []
    for spec in specs:
        if spec.force_frame.lower() != "ground" or (spec.point_id and spec.point_frame.lower() != "ground"):
            raise TlemError(
                f"ExternalForce {spec.name!r}: only forces and points expressed in ground are supported", loads or path
            )

        def cols(prefix: str, required: bool) -> np.ndarray | None:
            names = [prefix + a for a in "xyz"]
            missing = [n for n in names if n not in table.names]
            if missing:
                if required:
                    raise TlemError(
                        f"ExternalForce {spec.name!r}: columns {', '.join(missing)} are not in the table", path
                    )
                return None
            out = np.column_stack([table.column(n) for n in names])
            if not np.isfinite(out).any():
                raise TlemError(f"columns {', '.join(names)} hold no finite value", path)
            return out

        force = cols(spec.force_id, True)
        point = cols(spec.point_id, True) if spec.point_id else None
        torque = cols(spec.torque_id, False) if spec.torque_id else None
        if not np.isfinite(force).all():
            raise TlemError(f"ExternalForce {spec.name!r}: the force columns have missing values", path)
        plates.append((spec, force, point, torque))
    # the vertical: the axis carrying most of the force
    total = sum(np.abs(f) for _, f, _, _ in plates)
    axis = int(np.argmax(np.sum(total, axis=0)))
    normal = np.zeros(3)
    normal[axis] = 1.0
    if np.sum(sum(f for _, f, _, _ in plates)[:, axis]) < 0:
        normal[axis] = -1.0
    meta["vertical_from_forces"] = "+-"[int(normal[axis] < 0)] + "xyz"[axis]
    out = []
    for spec, force, point, torque in plates:
        fn = force @ normal
        loaded = fn > cop_threshold
        if point is None:
            raise TlemError(f"ExternalForce {spec.name!r} has no point of application", path)
        if loaded.any() and np.nanmedian(np.abs(point[loaded])) > 20.0:
            raise TlemError(
                f"ExternalForce {spec.name!r}: points of application of "
                f"{np.nanmedian(np.abs(point[loaded])):.0f} look like mm; OpenSim tables are in m",
                path,
            )
        tq = np.zeros_like(force) if torque is None else np.nan_to_num(torque)
        p0 = np.where(np.isfinite(point), point, 0.0)
        moment = np.cross(p0, force) + tq  # about the ground origin
        height = float(np.nanmedian((point @ normal)[loaded])) if loaded.any() else 0.0
        cop, free = cop_and_free_moment(force, moment, np.zeros(3), normal, height, cop_threshold)
        out.append(
            ForcePlate(
                name=spec.name,
                time=time,
                force=force,
                moment=moment,
                origin=np.zeros(3),
                cop=cop,
                free_moment=free,
                normal=normal,
                surface_height=height,
                side=spec.side,
                metadata={
                    "source": "opensim table",
                    "body": spec.body,
                    "columns": [spec.force_id, spec.point_id, spec.torque_id],
                },
            )
        )
    return out, meta


def read_opensim_trial(
    markers: str | Path | None,
    grf: str | Path | None = None,
    loads: str | Path | None = None,
    *,
    cop_threshold: float = COP_THRESHOLD_N,
) -> Trial:
    """A lab-frame trial from a ``.trc`` and/or a ground-reaction ``.mot`` (+ ExternalLoads ``.xml``)."""
    if markers is None and grf is None:
        raise TlemError("nothing to read: give a .trc or a ground-reaction .mot")
    trial = read_trc(markers) if markers is not None else None
    sources = list(trial.sources) if trial else []
    meta = dict(trial.metadata) if trial else {"format": "mot"}
    plates: list[ForcePlate] = []
    if grf is not None:
        plates, gmeta = read_grf(grf, loads, cop_threshold=cop_threshold)
        sources.append(Path(grf))
        if loads is not None:
            sources.append(Path(loads))
        meta.update(gmeta)
    warnings = list(trial.warnings) if trial else []
    warnings.extend(meta.pop("warnings", []))
    return Trial(
        sources=tuple(sources),
        markers=trial.markers if trial else None,
        plates=tuple(plates),
        metadata=meta,
        warnings=tuple(warnings),
    )
