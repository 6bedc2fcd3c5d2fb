"""Rows of numbers as text (symbio.tabular): exact, the same from Python and Polars."""

from __future__ import annotations

import io

import numpy as np
import pytest

from symbio import tabular
from symbio.tabular import format_rows, write_rows

HAS_POLARS = tabular.polars_available()


def _columns(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    cols = [rng.normal(size=n) * 10.0 ** rng.integers(-12, 12, n) for _ in range(5)]
    cols[1][::7] = np.nan
    cols[2][::11] = np.inf
    cols[3][::13] = -np.inf
    cols[4][:4] = [0.0, -0.0, 5e-324, 1.7976931348623157e308]
    status = np.array(["optimal", "infeasible", "failed"])[rng.integers(0, 3, n)]
    return [cols[0], status, *cols[1:]]


def _read_back(text: str, sep: str = ","):
    rows = [line.split(sep) for line in text.splitlines()]
    return rows, [[float(v) if v else np.nan for v in (r[0], *r[2:])] for r in rows]


@pytest.mark.parametrize("engine", ["python", pytest.param("polars", marks=pytest.mark.skipif(
    not HAS_POLARS, reason="polars not installed"))])
def test_numbers_read_back_exactly(engine):
    cols = _columns(3000)
    text = format_rows(cols, engine=engine)
    rows, values = _read_back(text)
    assert len(rows) == 3000 and text.endswith("\n") and "\r" not in text
    assert [r[1] for r in rows] == list(cols[1])
    numeric = np.column_stack([cols[0], *cols[2:]])
    expect = np.where(np.isfinite(numeric), numeric, np.nan)  # non-finite: empty cells
    got = np.array(values)
    assert np.array_equal(got, expect, equal_nan=True)
    assert np.array_equal(np.signbit(got[1:2]), np.signbit(expect[1:2]))  # -0.0 kept


@pytest.mark.skipif(not HAS_POLARS, reason="polars not installed")
def test_polars_and_python_write_the_same_numbers():
    cols = _columns(2000, seed=3)
    for sep, missing in ((",", ""), ("\t", "nan")):
        a = format_rows(cols, sep, missing=missing, engine="python")
        b = format_rows(cols, sep, missing=missing, engine="polars")
        def numbers(fields, missing=missing):
            return [None if v == missing else float(v) for v in (fields[0], *fields[2:])]

        for x, y in zip(a.splitlines(), b.splitlines(), strict=True):
            fx, fy = x.split(sep), y.split(sep)
            assert fx[1] == fy[1]
            assert numbers(fx) == numbers(fy)


def test_auto_uses_python_without_polars(monkeypatch):
    monkeypatch.setattr(tabular, "polars_available", lambda: False)
    monkeypatch.setattr(tabular, "POLARS_FROM_ROWS", 1)
    buf = io.BytesIO()
    write_rows(buf, [np.array([1e-05, 2.0])])
    assert buf.getvalue() == b"1e-05\n2.0\n"  # Python's repr


def test_bad_arguments():
    with pytest.raises(ValueError, match="engine"):
        format_rows([np.ones(2)], engine="fast")
    with pytest.raises(ValueError, match="different lengths"):
        format_rows([np.ones(2), np.ones(3)])
    assert format_rows([np.ones(0)]) == ""


@pytest.mark.parametrize("kinds", [1, 3, tabular.FEW_DISTINCT, tabular.FEW_DISTINCT + 1, 40])
def test_distinct_strings_index_every_row_by_first_appearance(kinds):
    rng = np.random.default_rng(kinds)
    words = np.array([f"s{k}" + "x" * k for k in range(kinds)])
    column = words[rng.integers(0, kinds, 500)]
    got, rows = tabular.distinct(column)
    assert rows.dtype == np.uint32 and rows.shape == column.shape
    assert [got[k] for k in rows] == list(column)  # every row its own string
    assert len(got) == len(set(column))  # each once
    # in order of first appearance (dict keeps insertion order)
    assert got == list(dict.fromkeys(column.tolist()))


def test_distinct_of_no_rows_and_of_a_list():
    words, rows = tabular.distinct(np.array([], dtype=str))
    assert words == [] and rows.shape == (0,)
    assert tabular.distinct(["b", "a", "b"])[0] == ["b", "a"]
    with pytest.raises(ValueError, match="one-dimensional"):
        tabular.distinct(np.array([["a"], ["b"]]))
