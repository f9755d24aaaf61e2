"""Broken inputs end in TlemError naming the file; mutated real files let nothing else escape."""

from __future__ import annotations

import re
import shutil
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers.c3d_synthetic import param_location
from helpers.trial_checks import assert_valid_trial
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tlem.errors import TlemError
from tlem.io import prepare, read_trial

EX = Path(__file__).resolve().parents[1] / "tlem" / "data" / "examples"
RAW = EX / "c3dorg-sample03" / "gait-raw.c3d"
S01 = EX / "opensim-subject01"
warnings.filterwarnings("ignore", category=RuntimeWarning)


def _expect_error(path: Path, **kw):
    with pytest.raises(TlemError) as info:
        trial = read_trial(path, **{k: v for k, v in kw.items() if k == "kinetics"})
        prepare(trial, kinetics=kw.get("kinetics", False))
    assert str(path) in str(info.value), str(info.value)
    return info.value


def _patch_c3d(tmp_path, name, group, param, values, fmt):
    blob = bytearray(RAW.read_bytes())
    off = param_location(bytes(blob), group, param)[0]
    data = struct.pack("<" + fmt * len(values), *values)
    blob[off : off + len(data)] = data
    p = tmp_path / name
    p.write_bytes(bytes(blob))
    return p


# DEC floats: the IEEE value of the same bits is 4× the DEC one, with the 16-bit words swapped
def _dec(x: float) -> float:
    b = struct.pack("<f", x * 4)
    return struct.unpack("<f", b[2:] + b[:2])[0]


BROKEN_C3D = {
    "empty": lambda p: p.write_bytes(b""),
    "random_bytes": lambda p: p.write_bytes(np.random.default_rng(0).integers(0, 256, 4000, dtype=np.uint8).tobytes()),
    "header_only": lambda p: p.write_bytes(RAW.read_bytes()[:512]),
    "params_cut": lambda p: p.write_bytes(RAW.read_bytes()[:3000]),
    "truncated_data": lambda p: p.write_bytes(RAW.read_bytes()[:100000]),
    "one_byte_short": lambda p: p.write_bytes(RAW.read_bytes()[:-600]),
    "text": lambda p: p.write_text("this is not a c3d file\n" * 50),
}


@pytest.mark.parametrize("kind", sorted(BROKEN_C3D))
def test_broken_c3d(tmp_path, kind):
    p = tmp_path / f"{kind}.c3d"
    BROKEN_C3D[kind](p)
    _expect_error(p)


def test_missing_file(tmp_path):
    _expect_error(tmp_path / "nothing.c3d")


def test_unknown_extension(tmp_path):
    p = tmp_path / "a.xyz"
    p.write_text("1")
    _expect_error(p)


def test_wrong_parameters_plate_type(tmp_path):
    p = _patch_c3d(tmp_path, "type9.c3d", "FORCE_PLATFORM", "TYPE", [9, 9], "h")
    assert "TYPE" in str(_expect_error(p))


def test_wrong_parameters_plate_channels(tmp_path):
    p = _patch_c3d(tmp_path, "chan.c3d", "FORCE_PLATFORM", "CHANNEL", [99] * 12, "h")
    assert "CHANNEL" in str(_expect_error(p))


def test_inconsistent_rates_c3d(tmp_path):
    p = _patch_c3d(tmp_path, "rate.c3d", "ANALOG", "RATE", [_dec(777.0)], "f")
    assert "rate" in str(_expect_error(p)).lower()


def test_unknown_point_units(tmp_path):
    p = _patch_c3d(tmp_path, "units.c3d", "POINT", "UNITS", [ord("q"), ord("q")], "B")
    assert "unit" in str(_expect_error(p))


def test_nan_only_plate_channel(tmp_path):
    ezc3d = pytest.importorskip("ezc3d")
    c = ezc3d.c3d(str(RAW))
    analogs = c["data"]["analogs"]
    analogs[0, 20, :] = np.nan  # FZ1
    c["data"]["analogs"] = analogs
    p = tmp_path / "nan.c3d"
    c.write(str(p))
    assert "FZ1" in str(_expect_error(p))


def test_all_markers_missing_c3d(tmp_path):
    ezc3d = pytest.importorskip("ezc3d")
    c = ezc3d.c3d(str(RAW))
    pts = c["data"]["points"]
    pts[:3] = np.nan
    c["data"]["points"] = pts
    p = tmp_path / "nomark.c3d"
    c.write(str(p))
    assert "missing" in str(_expect_error(p))


def test_no_plates_where_kinetics_asked():
    with pytest.raises(TlemError) as info:
        read_trial(S01 / "subject01_static.trc", kinetics=True)
    assert "subject01_static.trc" in str(info.value)


# ---- text formats
TRC_HEAD = (
    "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
    "{rate}\t{rate}\t{n}\t2\t{units}\nFrame#\tTime\tA\t\t\tB\nX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
)


def _trc(tmp_path, rows, rate=100, n=None, units="mm", name="x.trc"):
    p = tmp_path / name
    body = "\n".join("\t".join(str(v) for v in r) for r in rows)
    p.write_text(TRC_HEAD.format(rate=rate, n=len(rows) if n is None else n, units=units) + body + "\n")
    return p


def _rows(k=10, dt=0.01, missing=False):
    return [[i + 1, i * dt] + ([""] * 6 if missing else [1, 2, 3, 4, 5, 6]) for i in range(k)]


@pytest.mark.parametrize(
    "case",
    ["no_units", "unknown_units", "truncated", "rate", "all_missing", "no_markers", "garbage", "empty", "inf_frames"],
)
def test_broken_trc(tmp_path, case):
    if case == "no_units":
        p = _trc(tmp_path, _rows(), units="")
    elif case == "unknown_units":
        p = _trc(tmp_path, _rows(), units="furlong")
    elif case == "truncated":
        p = _trc(tmp_path, _rows(), n=20)
    elif case == "rate":
        p = _trc(tmp_path, _rows(dt=0.02), rate=100)
    elif case == "all_missing":
        p = _trc(tmp_path, _rows(missing=True))
    elif case == "no_markers":
        p = tmp_path / "x.trc"
        p.write_text(
            TRC_HEAD.replace("\t2\t", "\t0\t").replace("A\t\t\tB", "").format(rate=100, n=1, units="mm") + "1\t0\n"
        )
    elif case == "garbage":
        p = _trc(tmp_path, [[1, 0, "a", "b", "c", 1, 2, 3]])
    elif case == "inf_frames":  # a count float() reads but int() cannot take (found by test_io_text_fuzz)
        p = _trc(tmp_path, _rows(), n="inf")
    else:
        p = tmp_path / "x.trc"
        p.write_text("")
    _expect_error(p)


@pytest.mark.parametrize("case", ["no_endheader", "nrows", "nan_channel", "no_grf", "bad_xml", "xml_columns"])
def test_broken_mot(tmp_path, case):
    src = (S01 / "subject01_walk1_grf.mot").read_text()
    p = tmp_path / "g.mot"
    if case == "no_endheader":
        p.write_text(src.replace("endheader", "end"))
    elif case == "nrows":
        p.write_text(src.replace("nRows=1501", "nRows=1600"))
    elif case == "nan_channel":
        lines = src.splitlines()
        head = next(i for i, ln in enumerate(lines) if ln.startswith("time"))
        out = lines[: head + 1]
        for ln in lines[head + 1 :]:
            f = ln.split("\t")
            f[2] = "nan"
            out.append("\t".join(f))
        p.write_text("\n".join(out) + "\n")
    elif case == "no_grf":
        p.write_text("x\nversion=1\nendheader\ntime\ta\n0\t1\n0.1\t2\n")
    elif case == "bad_xml":
        p.write_text(src)
        (tmp_path / "g.xml").write_text("<ExternalLoads><objects>")
        with pytest.raises(TlemError) as info:
            read_trial(p)
        assert "g.xml" in str(info.value)
        return
    else:
        p.write_text(src)
        xml = (S01 / "subject01_walk1_grf.xml").read_text().replace("1_ground_force_v", "nope_force_v")
        (tmp_path / "g.xml").write_text(xml)
    _expect_error(p)


# ---- property test: mutated real files
SEEDS = {
    "c3d": RAW.read_bytes(),
    "trc": (S01 / "subject01_walk1.trc").read_bytes()[:20000],
    "mot": (S01 / "subject01_walk1_grf.mot").read_bytes()[:30000],
}


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    kind=st.sampled_from(sorted(SEEDS)),
    edits=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=12),
    region=st.sampled_from(["header", "params", "anywhere"]),
    cut=st.one_of(st.none(), st.floats(0, 1)),
)
def test_mutated_files_raise_only_tlem_error(tmp_path, kind, edits, region, cut):
    blob = bytearray(SEEDS[kind])
    span = {"header": 512, "params": 12000, "anywhere": len(blob)}[region]
    span = min(span, len(blob))
    for where, value in edits:
        blob[int(where * span)] = value
    if cut is not None:
        blob = blob[: int(cut * len(blob))]
    p = tmp_path / f"m.{kind}"
    p.write_bytes(bytes(blob))
    try:
        trial = prepare(read_trial(p))
    except TlemError as error:
        assert str(p) in str(error)
        return
    assert_valid_trial(trial)


# ---- issue 28's corpus: text files whose message pointed at the wrong cause
def test_trc_line_numbers_count_the_blank_line(tmp_path):
    """TRC_HEAD ends with the usual blank line 6: the first data row is line 7 (it was called line 6)."""
    p = _trc(tmp_path, [[1, 0, "a", "b", "c", 1, 2, 3]])
    assert "line 7: 'a' is not a number" in str(_expect_error(p))
    p = _trc(tmp_path, [[1, 0, 1, 2, 3, 4, 5, 6], [2, 0.01, 1, 2, 3, 4, "x", 6]], name="second.trc")
    assert "line 8: 'x' is not a number" in str(_expect_error(p))


def test_a_trc_separated_by_spaces_is_read(tmp_path):
    """Was "the TRC header has no DataRate": the same file with spaces for tabs reads the same."""
    tabs = _trc(tmp_path, _rows())
    spaced = tmp_path / "spaced.trc"
    spaced.write_text("\n".join(" ".join(line.split("\t")).strip() for line in tabs.read_text().splitlines()) + "\n")
    a, b = read_trial(tabs).markers, read_trial(spaced).markers
    assert a.names == b.names == ("A", "B")
    np.testing.assert_array_equal(a.positions, b.positions)
    # with spaces a missing marker cannot be told from the next one: said, with the line
    rows = _rows()
    rows[3][5:8] = []
    short = tmp_path / "short.trc"
    short.write_text(
        " ".join(TRC_HEAD.format(rate=100, n=10, units="mm").replace("\t", " ").split(" "))
        + "\n".join(" ".join(str(v) for v in r) for r in rows)
        + "\n"
    )
    assert "line 10: 5 fields, the header names 8" in str(_expect_error(short))


def test_a_trc_row_that_lost_a_field_is_refused_with_its_line(tmp_path):
    """The bundled walk with its 10th field dropped from every row (the markers after it shifted by one coordinate)
    read as a whole trial with one marker gap, and its run ended in a ValueError traceback ("the floor cannot be
    found"). The row's trailing tab made its field count the header's: the row ends inside a marker."""
    lines = (S01 / "subject01_walk1.trc").read_text().splitlines()
    for k in range(6, len(lines)):
        if lines[k].strip():
            fields = lines[k].split("\t")
            del fields[9]
            lines[k] = "\t".join(fields)
    walk = tmp_path / "walk.trc"
    walk.write_text("\n".join(lines) + "\n")
    assert "line 7: 124 fields up to its last value, which ends inside a marker" in str(_expect_error(walk))
    # one row is enough, and a field too many is said the same way
    rows = _rows()
    rows[4] = rows[4][:5] + rows[4][6:]
    assert "line 11: 7 fields" in str(_expect_error(_trc(tmp_path, rows, name="one.trc")))
    rows = _rows()
    rows[2][5:] = [9]  # the second marker left out (blank), and a value one too many
    assert "line 9: 6 fields" in str(_expect_error(_trc(tmp_path, rows, name="extra.trc")))


@pytest.mark.parametrize("form", ["trailing_tab", "blank_last_marker", "last_marker_left_out", "all_left_out"])
def test_trc_rows_as_tools_write_them_are_read(tmp_path, form):
    """What real files do stays read: a tab after the last field (OpenSim, Motion Analysis), a blank last marker
    written as empty fields, or its fields left out (the row then ends after a whole marker)."""
    rows = _rows()
    if form == "trailing_tab":
        rows = [r + [""] for r in rows]
    elif form == "blank_last_marker":
        rows[3][5:8] = ["", "", ""]
    elif form == "last_marker_left_out":
        rows[3][5:8] = []
    else:
        rows[3][2:8] = []
    m = read_trial(_trc(tmp_path, rows)).markers
    assert m.positions.shape == (10, 2, 3)
    left_out = {"blank_last_marker": [1], "last_marker_left_out": [1], "all_left_out": [0, 1]}.get(form, [])
    assert np.isnan(m.positions[3]).all(axis=1).tolist() == [i in left_out for i in (0, 1)]
    assert np.isfinite(np.delete(m.positions, 3, axis=0)).all()


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-le", "utf-16-be"])
def test_a_utf16_trc_is_read(tmp_path, encoding):
    """Was "not a text file (binary content)": Windows tools save "Unicode" text as UTF-16."""
    tabs = _trc(tmp_path, _rows())
    wide = tmp_path / "wide.trc"
    wide.write_bytes(tabs.read_text().encode(encoding))
    np.testing.assert_array_equal(read_trial(wide).markers.positions, read_trial(tabs).markers.positions)


def test_external_loads_naming_a_missing_datafile(tmp_path):
    """`--grf loads.xml` whose datafile is missing said "not an OpenSim table" (the .xml read as the table)."""
    trc = tmp_path / "walk.trc"
    trc.write_bytes((S01 / "subject01_walk1.trc").read_bytes())
    xml = (S01 / "subject01_walk1_grf.xml").read_text()
    loads = tmp_path / "loads.xml"
    loads.write_text(re.sub(r"<datafile>[^<]*</datafile>", "<datafile>gone_grf.mot</datafile>", xml))
    for args in ((trc,), (loads,)):
        with pytest.raises(TlemError) as info:
            read_trial(*args, **({"grf": loads} if args == (trc,) else {}))
        msg = str(info.value)
        gone = tmp_path / "gone_grf.mot"
        assert msg.startswith(f"{loads}: the ExternalLoads file's datafile {gone} does not exist"), msg
    # the datafile present: --grf loads.xml reads the ground reactions through it
    (tmp_path / "gone_grf.mot").write_bytes((S01 / "subject01_walk1_grf.mot").read_bytes())
    assert len(read_trial(trc, grf=loads).plates) == 2


@pytest.mark.parametrize(
    "trial, given, reason",
    [
        ("gait-pig.c3d", {"grf": "walk_grf.mot"}, "a .c3d trial carries its own force plates"),
        ("gait-pig.c3d", {"loads": "walk_grf.xml"}, "a .c3d trial carries its own force plates"),
        ("walk.csv", {"grf": "walk_grf.mot"}, "a .csv trial carries its own ground reactions"),
        ("walk_grf.mot", {"grf": "other_grf.mot"}, "the trial given is a ground-reaction table itself"),
    ],
)
def test_a_ground_reaction_file_the_trial_cannot_use_is_refused(tmp_path, trial, given, reason):
    """`tlem run gait-pig.c3d --grf subject01_walk1_grf.mot` ran on the c3d's plates, its contact forces byte for
    byte those of the run without --grf, while summary.json listed the .mot as an input: --grf FILE is a .trc
    trial's ground reactions (docs/io.md, the option's help), and read_trial now refuses it for another kind."""
    shutil.copy(EX / "c3dorg-sample03" / "gait-pig.c3d", tmp_path / "gait-pig.c3d")
    for name in ("walk_grf.mot", "other_grf.mot"):
        shutil.copy(S01 / "subject01_walk1_grf.mot", tmp_path / name)
    shutil.copy(S01 / "subject01_walk1_grf.xml", tmp_path / "walk_grf.xml")
    (tmp_path / "walk.csv").write_text("# tlem-csv 1\n# length_unit: mm\ntime,A:x,A:y,A:z\n0,1,2,3\n0.01,1,2,3\n")
    kw = {k: tmp_path / v for k, v in given.items()}
    with pytest.raises(TlemError) as info:
        read_trial(tmp_path / trial, **kw)
    option, value = next(iter(kw.items()))
    assert str(info.value).startswith(f"{tmp_path / trial}: --{option} {value}: {reason}"), str(info.value)
    # with a .trc the same file is read as its ground reactions
    shutil.copy(S01 / "subject01_walk1.trc", tmp_path / "elsewhere.trc")
    assert len(read_trial(tmp_path / "elsewhere.trc", grf=tmp_path / "walk_grf.mot").plates) == 2


def test_a_loads_file_that_is_not_there_is_refused(tmp_path):
    """`tlem inspect walk.trc --loads nosuch.xml` read on (exit 0) where no ground-reaction table sat beside the
    trial: the missing --loads file is an error now, naming it."""
    from tlem.io import read_trial

    shutil.copy(EX / "opensim-subject01" / "subject01_walk1.trc", tmp_path / "walk.trc")
    with pytest.raises(TlemError, match="no such file") as error:
        read_trial(tmp_path / "walk.trc", loads=tmp_path / "nosuch.xml")
    assert "nosuch.xml" in str(error.value)
