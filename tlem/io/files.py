"""Writing one text file whole or not at all (a temporary file beside it, renamed into place)."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from pathlib import Path

import numpy as np


def current_umask() -> int:
    """The process's umask (read by setting and restoring it: there is no other way in the os module)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8, LF) through a temporary file beside it, renamed into place when complete."""
    return write_chunks_atomic(path, (text,))


def write_chunks_atomic(path: Path, chunks) -> Path:
    """:func:`write_text_atomic` of the texts ``chunks`` yields, one after the other: a long table written a part
    at a time, never held whole in memory."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            for text in chunks:
                fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~current_umask())  # mkstemp makes 0600; the file gets what open() would give
        os.replace(tmp, path)
    except BaseException as error:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(error, OSError) and error.filename is None:
            error.filename = str(path)  # a full disk names the file being written, not the temporary
        raise
    return path


def csv_text(table, float_format: str, header: bool = True) -> str:
    """``table.to_csv(index=False, header=header, float_format=float_format)`` of a pandas DataFrame, the same bytes
    (pandas writes through the csv module too, a float ``x`` as ``float_format % x`` and NaN as an empty field), with
    the floats formatted once per distinct value of a column (exact bits: -0.0 keeps its sign) instead of once per
    cell: pandas's per-cell formatting was most of a run's table writing (docs/performance.md). Tables of other
    kinds (dates, durations, categories, repeated or no column names) are pandas's own ``to_csv``."""
    kinds = [table[name].dtype for name in table.columns] if table.columns.is_unique else []
    if not kinds or any(getattr(k, "kind", "O") in "mM" or str(k) == "category" for k in kinds):
        return table.to_csv(index=False, header=header, float_format=float_format)
    columns = []
    for name in table.columns:
        values = table[name].to_numpy()
        if values.dtype.kind == "f":
            bits, where = np.unique(values.view(f"u{values.dtype.itemsize}"), return_inverse=True)
            text = np.array(["" if np.isnan(x) else float_format % x for x in bits.view(values.dtype)], dtype=object)
            columns.append(text[where.reshape(-1)])
        else:  # text, integers, objects: as the csv module writes them, a missing value (None, NaN) empty
            missing = table[name].isna().to_numpy()
            if missing.any():
                values = values.astype(object)
                values[missing] = ""
            columns.append(values)
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    if header:
        writer.writerow(table.columns)
    writer.writerows(zip(*columns, strict=True))
    return out.getvalue()
