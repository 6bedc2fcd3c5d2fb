"""Tables of the studies: CSV files (with '#' comment lines describing them) and the
formatting of numbers and cells in report.md."""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from symbio.atomic import write_text
from symbio.model.text import one_line

__all__ = ["fmt_num", "md_cell", "write_table"]


def md_cell(text: str) -> str:
    r"""``text`` as the content of a Markdown table cell (or a one-line quote): on one line
    (:func:`symbio.model.text.one_line`), with backslashes, ``|`` (the cell separator),
    ``<`` (raw HTML) and brackets (links, images) escaped; ``**bold**`` stays.

    >>> print(md_cell("a | b\\|c <script>[x](javascript:y)\n# h"))
    a \| b\\\|c \<script>\[x\](javascript:y) # h
    """
    out = one_line(text)
    for c in "\\|<[]":
        out = out.replace(c, "\\" + c)
    return out


def write_table(path: Path, columns: dict[str, Sequence[Any]], header: Sequence[str]) -> None:
    """Write columns of equal length as CSV with '#' comment lines first (atomically)."""
    names = list(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    buf = io.StringIO(newline="")
    for line in header:
        buf.write(f"# {one_line(line)}\n")
    w = csv.writer(buf)
    w.writerow(names)
    for k in range(n):
        w.writerow([_fmt(columns[c][k]) for c in names])
    write_text(path, buf.getvalue(), newline="")


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (np.integer, np.bool_)):
        return str(v.item())
    return str(v)


def fmt_num(x: float | None, unit: str = "") -> str:
    """A number for the report: 3–4 significant digits, with its unit."""
    if x is None or not np.isfinite(x):
        s = "n/a"
    elif x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        s = f"{x:.2e}"
    else:
        s = f"{x:.4g}"
    return f"{s} {unit}".strip()
