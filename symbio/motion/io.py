"""Motion files by suffix: markers (CSV, TRC, C3D) and angles (CSV, .mot/.sto).

The readers and writers live in :mod:`symbio.motion.formats`, one module per format, each
documenting what it reads and writes; this module picks one by the file's suffix and
re-exports them all (``from symbio.motion.io import read_sto`` keeps working).

Every reader error is a :class:`MotionError` naming the file, the column and/or line and
what was expected. The angle readers reject unknown columns and need ``inDegrees`` stated
(:mod:`symbio.motion.formats.angles`).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal

from symbio.model import Model
from symbio.motion.data import AngleData, MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import Axes, PathLike, Table, _lines, length_factor
from symbio.motion.formats.angles import _OPENSIM_VALUE, angles_from_table
from symbio.motion.formats.c3d import read_c3d, write_c3d
from symbio.motion.formats.csv_files import (
    read_angles_csv,
    read_csv_table,
    read_markers_csv,
    write_csv,
    write_markers_csv,
)
from symbio.motion.formats.sto import read_sto, read_sto_table, write_sto
from symbio.motion.formats.trc import read_trc, write_trc

__all__ = [
    "ANGLE_SUFFIXES",
    "MARKER_SUFFIXES",
    "Axes",
    "PathLike",
    "Table",
    "angles_from_table",
    "csv_holds_markers",
    "length_factor",
    "read_angles",
    "read_angles_csv",
    "read_c3d",
    "read_csv_table",
    "read_markers",
    "read_markers_csv",
    "read_sto",
    "read_sto_table",
    "read_trc",
    "write_c3d",
    "write_csv",
    "write_markers",
    "write_markers_csv",
    "write_sto",
    "write_trc",
]


MARKER_SUFFIXES = (".csv", ".trc", ".c3d")
ANGLE_SUFFIXES = (".csv", ".sto", ".mot", ".toml")  # .toml: formulas of time


def read_markers(
    path: PathLike, *, units: str | None = None, axes: Axes = ("X", "Y")
) -> MarkerData:
    """Markers from a .csv, .trc or .c3d file (by suffix)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        if tuple(axes) != ("X", "Y"):
            raise MotionError("axes= applies to TRC and C3D files, not CSV", file=path)
        return read_markers_csv(path, units=units)
    if suffix == ".trc":
        return read_trc(path, axes=axes, units=units)
    if suffix == ".c3d":
        return read_c3d(path, axes=axes, units=units)
    raise MotionError(
        f"unknown marker file type {suffix!r} (expected {MARKER_SUFFIXES})", file=path
    )


def write_markers(path: PathLike, data: MarkerData, **options) -> Path:
    """Write markers to a .csv, .trc or .c3d file (by suffix), notes in its header."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return write_markers_csv(path, data, **options)
    if suffix == ".trc":
        return write_trc(path, data, **options)
    if suffix == ".c3d":
        return write_c3d(path, data, **options)
    raise MotionError(
        f"unknown marker file type {suffix!r} (expected {MARKER_SUFFIXES})", file=path
    )


def read_angles(
    path: PathLike,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping | None = None,
) -> AngleData:
    """Angles from a .csv, .sto or .mot file, or formulas of time in a .toml file
    (:mod:`~symbio.motion.formats.formulas`; by suffix); ``names`` maps more column names
    to joints (column → (joint, :class:`~symbio.model.Coordinate`))."""
    suffix = Path(path).suffix.lower()
    options = dict(in_degrees=in_degrees, kind=kind, ignore=ignore, names=names)
    if suffix == ".toml":
        from symbio.motion.formats.formulas import read_formulas

        return read_formulas(path, model, **options)
    if suffix == ".csv":
        return read_angles_csv(path, model, **options)
    if suffix in (".sto", ".mot"):
        return read_sto(path, model, **options)
    raise MotionError(f"unknown angle file type {suffix!r} (expected {ANGLE_SUFFIXES})", file=path)


def csv_holds_markers(path: PathLike, model: Model, names: Iterable[str] = ()) -> bool:
    """Whether a CSV holds marker columns (``<name>_x``/``<name>_y``, not the support's)
    rather than angles (columns named after joints or segments)."""
    tab_labels = []
    for text in _lines(path):
        if text.strip() and not text.lstrip().startswith("#"):
            tab_labels = [c.strip() for c in next(csv.reader([text]))][1:]
            break
    known = {j.name for j in model.joints} | {s.name for s in model.segments} | set(names)
    known |= {c.name for j in model.joints for c in j.coordinates}
    return not any((_OPENSIM_VALUE.fullmatch(c) or c in known) for c in tab_labels)
