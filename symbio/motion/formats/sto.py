"""OpenSim .sto/.mot angle files (read and written): ``name``, ``version=1``, ``nRows``,
``nColumns``, ``inDegrees``, ``key=value`` notes, ``endheader``, tab-separated ``time`` and
coordinate columns.

Unlike OpenSim, the reader rejects unknown columns (name them in ``ignore`` to skip them)
and needs ``inDegrees`` stated — in the header, or by the caller when the header has none
(:mod:`symbio.motion.formats.angles`; ../shared/DESIGN.md, "Known behaviour").
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal

import numpy as np

from symbio.atomic import replacing_file
from symbio.model import Model
from symbio.motion.data import AngleData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import (
    PathLike,
    Table,
    _body_table,
    _convert_columns,
    _lines,
    _meta_lines,
    _one_line,
)
from symbio.motion.formats.angles import angles_from_table
from symbio.tabular import write_rows


def read_sto_table(path: PathLike) -> Table:
    """An OpenSim .sto/.mot file as written (no unit conversion): header lines until
    ``endheader`` (the first line, when it has no ``=``, is the name; ``key=value`` lines
    are meta; old .mot ``datacolumns``/``datarows``/``range`` lines are accepted, other
    free text is kept as ``description``), then
    the column labels and rows (tab- or space-separated)."""
    lines = _lines(path)
    meta: dict[str, str] = {}
    meta_lines: dict[str, int] = {}
    name = ""
    end = next((k for k, s in enumerate(lines) if s.strip().lower() == "endheader"), None)
    if end is None:
        raise MotionError("no 'endheader' line (expected an OpenSim .sto/.mot header)", file=path)
    for k, text in enumerate(lines[:end]):
        s = text.strip()
        if "=" in s:
            key, value = s.split("=", 1)
            meta[key.strip()] = value.strip()
            meta_lines[key.strip()] = k + 1
        elif k == 0:
            name = s
        elif s and s.split()[0] not in ("datacolumns", "datarows", "range"):
            # free text, as OpenSim writes it ("Units are S.I. units ...", "Angles are in
            # degrees."): OpenSim reads past it, and so does symbio
            meta["description"] = " ".join(p for p in (meta.get("description", ""), s) if p)
    k = end + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    if k == len(lines):
        raise MotionError("no column labels after 'endheader'", file=path, line=end + 1)

    def split(s: str) -> list[str]:
        return s.split("\t") if "\t" in s else s.split()

    labels = split(lines[k].rstrip())
    body = lines[k + 1 :]
    del lines
    sep = "\t" if "\t" in next((s for s in body if s.strip()), "") else None
    tab = _body_table(path, labels, k + 1, body, split, sep, meta, meta_lines, name)
    for key, count in (("nRows", tab.t.size), ("nColumns", len(labels))):
        if key in meta:
            try:
                ok = int(meta[key]) == count
            except ValueError:
                ok = False
            if not ok:
                raise MotionError(
                    f"{key}={meta[key]} but the file has {count}", file=path, line=meta_lines[key]
                )
    return tab


def read_sto(
    path: PathLike,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping | None = None,
) -> AngleData:
    """Angles from an OpenSim .mot/.sto: columns named after joints (OpenSim coordinates
    are relative, θ = φ_child − φ_parent), the joints' ``coordinates`` or ``names``, or
    segments; ``inDegrees=yes|no`` honoured (a missing line needs ``in_degrees``); unknown
    columns are an error (see module doc)."""
    return angles_from_table(
        read_sto_table(path), model, in_degrees=in_degrees, kind=kind, ignore=ignore,
        names=names,
    )


def sto_header(
    name: str, n_rows: int, columns: Iterable[str], *, in_degrees: bool = False,
    notes: str = "", synthetic: bool = False, source: str = "",
) -> str:
    """The header of an OpenSim .sto/.mot file of ``n_rows`` rows (``version=1``, ``nRows``,
    ``nColumns``, ``inDegrees``, symbio's own keys, ``endheader``) and its column-label
    line (``time`` first), every free text on one line."""
    columns = list(columns)
    head = [
        _one_line(name) or "symbio",
        "version=1",
        f"nRows={n_rows}",
        f"nColumns={len(columns) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        *_meta_lines(
            {
                "synthetic": "yes" if synthetic else "",
                "source": source,
                "notes": notes,
            }
        ),
        "endheader",
        "\t".join(["time", *columns]),
    ]
    return "".join(h + "\n" for h in head)


def write_sto(
    path: PathLike,
    t: np.ndarray,
    columns: Mapping[str, np.ndarray],
    in_degrees: bool = False,
    name: str = "symbio",
    *,
    linear: Iterable[str] = (),
    notes: str = "",
    synthetic: bool = False,
    source: str = "",
) -> Path:
    """Write an OpenSim .sto/.mot file. ``columns`` are in SI (angles in rad); with
    ``in_degrees`` the angle columns are written in degrees and the header says
    ``inDegrees=yes``; ``linear`` names columns that are lengths [m], never converted."""
    t = np.asarray(t, float)
    cols = _convert_columns(columns, in_degrees, linear, t.size)
    head = sto_header(name, t.size, cols, in_degrees=in_degrees, notes=notes,
                      synthetic=synthetic, source=source)
    path = Path(path)
    with replacing_file(path, "wb") as f:  # whole or not at all
        f.write(head.encode())
        write_rows(f, [t, *cols.values()], "\t", missing="nan")
    return path
