"""tlem.io.files.csv_text writes the bytes pandas's ``to_csv`` writes (the independent implementation it replaced in
cycles.csv and the cohort table), on the values that differ between formatters: NaN, -0.0, float32, large and small
exponents, repeated values, text that needs quoting."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tlem.io.files import csv_text


def _table(rows: int = 400, seed: int = 3) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    value = rng.normal(0.0, 1.0, rows) * 10.0 ** rng.integers(-9, 9, rows)
    value[::7] = np.nan
    value[1::11] = -0.0
    value[2::11] = 0.0
    value[3::13] = value[4::13][: value[3::13].size]  # repeated values: one formatting, many cells
    return pd.DataFrame(
        {
            "side": rng.choice(["r", "l"], rows),
            "cycle": rng.integers(0, 5, rows),
            "percent": np.tile(np.linspace(0.0, 100.0, 101), rows // 101 + 1)[:rows],
            "quantity": rng.choice(["angle", 'a "quoted" word', "with, comma", "N·m/kg"], rows),
            "value": value,
            "single": value.astype(np.float32),
            "mixed": np.array([None if k % 5 == 0 else ("x" if k % 2 else 1.5) for k in range(rows)], dtype=object),
            "text_or_nan": np.array([np.nan if k % 3 == 0 else "N" for k in range(rows)], dtype=object),
        }
    )


@pytest.mark.parametrize("header", [True, False])
@pytest.mark.parametrize("float_format", ["%.6g", "%.3f", "%.17g"])
def test_csv_text_is_pandas_to_csv(header, float_format):
    table = _table()
    assert csv_text(table, float_format, header=header) == table.to_csv(
        index=False, header=header, float_format=float_format
    )


def test_negative_zero_and_nan_are_kept_apart():
    table = pd.DataFrame({"v": [0.0, -0.0, np.nan, -0.0, 0.0], "k": range(5)})
    assert csv_text(table, "%.6g") == "v,k\n0,0\n-0,1\n,2\n-0,3\n0,4\n"


def test_an_empty_table_is_its_header():
    table = pd.DataFrame({"a": pd.Series(dtype=object), "value": pd.Series(dtype=float)})
    assert csv_text(table, "%.6g") == table.to_csv(index=False, float_format="%.6g") == "a,value\n"


@pytest.mark.parametrize(
    "table",
    [
        pd.DataFrame({"t": pd.to_datetime(["2020-01-01", None]), "v": [1.5, 2.0]}),
        pd.DataFrame({"d": pd.to_timedelta([1.5, None], unit="s"), "v": [1.5, 2.0]}),
        pd.DataFrame({"c": pd.Categorical([1.123456789, 2.0]), "v": [1.5, 2.0]}),
        pd.DataFrame([[1.5, 2.0]], columns=["a", "a"]),
        pd.DataFrame(index=range(3)),
    ],
    ids=["dates", "durations", "categories", "repeated names", "no columns"],
)
def test_other_kinds_of_tables_are_written_as_pandas_writes_them(table):
    assert csv_text(table, "%.6g") == table.to_csv(index=False, float_format="%.6g")
