"""Rows of numbers as delimited text, exactly and fast: the data lines of symbio's CSV and
OpenSim ``.sto`` outputs.

Every number is written in its shortest form that reads back to the same double
(Python's ``repr``; the same digits from Polars' writer), a non-finite value as
``missing``. Long tables are formatted by `Polars <https://pola.rs>`_ when it is installed
(``pip install "symbio[fast]"``: about 0.4 µs per row of 25 fields on two cores, against
17 µs in Python); short ones in Python, which needs no import.

>>> import numpy as np
>>> print(format_rows([np.array([0.0, 0.005]), ["optimal", "infeasible"],
...                    np.array([1.5, np.nan])]), end="")
0.0,optimal,1.5
0.005,infeasible,
"""

from __future__ import annotations

import importlib.util
import io
import math
from collections.abc import Sequence
from typing import BinaryIO

import numpy as np

__all__ = ["ENGINES", "distinct", "format_rows", "polars_available", "write_rows"]

#: ``format_rows`` engines: "auto" picks Polars for long tables when it is installed
ENGINES = ("auto", "python", "polars")

#: from this many rows "auto" uses Polars (its import costs about as much as formatting
#: 10,000 rows in Python)
POLARS_FROM_ROWS = 10_000


def polars_available() -> bool:
    """True when Polars can be imported (the ``fast`` extra)."""
    return importlib.util.find_spec("polars") is not None


def write_rows(
    fh: BinaryIO,
    columns: Sequence[np.ndarray | Sequence[str]],
    sep: str = ",",
    *,
    missing: str = "",
    engine: str = "auto",
) -> None:
    """Write the rows of ``columns`` (each a float array or a sequence of strings, all of
    one length) to the binary file ``fh`` as UTF-8 text, one line per row (LF), fields
    joined by ``sep``; floats exact (shortest round-trip form), non-finite floats as
    ``missing``. Strings are written as they are: they must not hold ``sep``, quotes or
    line breaks (symbio's are statuses). ``engine``: "python", "polars" (ImportError
    without it) or "auto" (Polars from :data:`POLARS_FROM_ROWS` rows when installed)."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    cols = [c if _is_text(c) else np.asarray(c, dtype=float) for c in columns]
    n = len(cols[0]) if cols else 0
    if any(len(c) != n for c in cols):
        raise ValueError("columns of different lengths")
    if n == 0:
        return
    if engine == "polars" or (
        engine == "auto" and n >= POLARS_FROM_ROWS and polars_available()
    ):
        _polars_rows(fh, cols, sep, missing)
    else:
        fh.write(_python_rows(cols, sep, missing).encode())


def format_rows(
    columns: Sequence[np.ndarray | Sequence[str]],
    sep: str = ",",
    *,
    missing: str = "",
    engine: str = "auto",
) -> str:
    """The text :func:`write_rows` writes, as a string."""
    buf = io.BytesIO()
    write_rows(buf, columns, sep, missing=missing, engine=engine)
    return buf.getvalue().decode()


def _is_text(c) -> bool:
    if isinstance(c, np.ndarray):
        return c.dtype.kind in "USO"
    return len(c) > 0 and isinstance(c[0], str)


#: :func:`distinct` compares with each distinct string in turn up to this many, then sorts
FEW_DISTINCT = 8


def distinct(column: Sequence[str] | np.ndarray) -> tuple[list[str], np.ndarray]:
    """The distinct strings of ``column`` in order of first appearance, and each row's index
    into them (uint32): a few (statuses) by one comparison pass each, which is ten times
    faster than sorting the rows; more than :data:`FEW_DISTINCT` by ``numpy.unique``.

    >>> distinct(["optimal", "optimal", "infeasible", "optimal"])
    (['optimal', 'infeasible'], array([0, 0, 1, 0], dtype=uint32))
    """
    a = np.asarray(column, dtype=str)
    if a.ndim != 1:
        raise ValueError(f"a column is one-dimensional, got shape {a.shape}")
    rows = np.zeros(a.shape, dtype=np.uint32)
    words: list[str] = []
    left = np.ones(a.shape, dtype=bool)
    start = 0
    while len(words) < FEW_DISTINCT:
        ahead = np.flatnonzero(left[start:])
        if not ahead.size:
            return words, rows
        start += int(ahead[0])
        same = a == a[start]
        rows[same] = len(words)
        left &= ~same
        words.append(str(a[start]))
    if not left.any():
        return words, rows
    uniq, first, inverse = np.unique(a, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # by first appearance, as above
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return [str(w) for w in uniq[order]], rank[inverse].astype(np.uint32)


def _python_rows(cols: list, sep: str, missing: str) -> str:
    finite = math.isfinite
    as_text = [
        list(c) if _is_text(c) else [repr(v) if finite(v) else missing for v in c.tolist()]
        for c in cols
    ]
    return "".join(sep.join(row) + "\n" for row in zip(*as_text, strict=True))


def _polars_rows(fh: BinaryIO, cols: list, sep: str, missing: str) -> None:
    """The rows by Polars' CSV writer: a frame of the columns as they are (no stacking),
    text columns from their distinct strings (a few statuses), non-finite numbers as
    nulls (written as ``missing``)."""
    import polars as pl

    series = []
    for i, c in enumerate(cols):
        if _is_text(c):  # a few distinct strings: each once, then gathered row by row
            words, rows = distinct(c)
            series.append(pl.Series(f"c{i}", words, dtype=pl.String).gather(rows))
        else:
            c = np.asarray(c, dtype=float)
            if not np.isfinite(c).all():  # ±inf → NaN → null, written as ``missing``
                c = np.where(np.isfinite(c), c, np.nan)
                series.append(pl.Series(f"c{i}", c, nan_to_null=True))
            else:
                series.append(pl.Series(f"c{i}", c))
    pl.DataFrame(series).write_csv(
        fh, separator=sep, include_header=False, null_value=missing,
        line_terminator="\n", quote_style="never",
    )
