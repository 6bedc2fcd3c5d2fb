"""CSV motion files: markers and angles (read and written).

- marker CSV: ``# key=value`` header lines (``units``, ``synthetic``, ``source``,
  ``notes``), then ``time,S_x,S_y,E_x,E_y,…``;
- angle CSV: ``# key=value`` header lines (``inDegrees``, …), then ``time,S,E[,S0_x,S0_y]``
  — columns named after joints (relative θ) or after segments (absolute φ), optionally
  the support origin ``<support>_x``, ``<support>_y`` [m]; unknown columns are an error
  and ``inDegrees`` must be stated (:mod:`symbio.motion.formats.angles`).

(Named ``csv_files`` so that it is never mistaken for the standard library's ``csv``.)
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal

import numpy as np

from symbio.atomic import replacing_file
from symbio.model import Model
from symbio.motion.data import AngleData, MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import (
    PathLike,
    Table,
    _body_table,
    _convert_columns,
    _flag_meta,
    _fmt,
    _lines,
    _meta_lines,
    _resolve_units,
    length_factor,
)
from symbio.motion.formats.angles import angles_from_table


def read_csv_table(path: PathLike) -> Table:
    """A CSV file: ``# key=value`` comment lines (meta), one label line starting with
    ``time``, then numeric rows."""
    lines = _lines(path)
    meta: dict[str, str] = {}
    meta_lines: dict[str, int] = {}
    k = 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        text = lines[k].lstrip()[1:].strip() if lines[k].strip() else ""
        if "=" in text:
            key, value = text.split("=", 1)
            meta[key.strip()] = value.strip()
            meta_lines[key.strip()] = k + 1
        k += 1
    if k == len(lines):
        raise MotionError("no column labels (expected a line 'time,…')", file=path)
    labels = next(csv.reader([lines[k]]))
    body = lines[k + 1 :]
    del lines
    return _body_table(path, labels, k + 1, body, _csv_fields, ",", meta, meta_lines)


def _csv_fields(text: str) -> list[str]:
    return next(csv.reader([text]))


def write_csv(
    path: PathLike,
    t: np.ndarray,
    columns: Mapping[str, np.ndarray],
    in_degrees: bool = False,
    *,
    linear: Iterable[str] = (),
    notes: str = "",
    synthetic: bool = False,
    source: str = "",
) -> Path:
    """Write angle columns (in SI: rad; written in degrees when ``in_degrees``, except the
    ``linear`` columns, lengths in m) to a CSV that :func:`read_angles_csv` reads back."""
    t = np.asarray(t, float)
    cols = _convert_columns(columns, in_degrees, linear, t.size)
    head = _meta_lines(
        {
            "inDegrees": "yes" if in_degrees else "no",
            "synthetic": "yes" if synthetic else "no",
            "source": source,
            "notes": notes,
        }
    )
    path = Path(path)
    with replacing_file(path, "w", newline="") as f:  # whole or not at all
        f.write("# symbio angles\n")
        f.writelines(f"# {h}\n" for h in head)
        f.write(",".join(["time", *cols]) + "\n")
        for k in range(t.size):
            f.write(",".join(_fmt([t[k], *(v[k] for v in cols.values())])) + "\n")
    return path


def write_markers_csv(path: PathLike, data: MarkerData, *, units: str = "m") -> Path:
    """Write marker trajectories (``time,S_x,S_y,…``) in ``units``, with the data's
    synthetic flag, source and notes in the header."""
    scale = 1.0 / length_factor(units)
    head = _meta_lines(
        {
            "units": units,
            "synthetic": "yes" if data.synthetic else "no",
            "source": data.source,
            "notes": data.notes,
        }
    )
    path = Path(path)
    with replacing_file(path, "w", newline="") as f:  # whole or not at all
        f.write("# symbio marker data\n")
        f.writelines(f"# {h}\n" for h in head)
        f.write(",".join(["time", *(f"{n}_{a}" for n in data.markers for a in "xy")]) + "\n")
        for k in range(data.n_frames):
            vals = [data.t[k]]
            for xy in data.markers.values():
                vals += list(xy[k] * scale)
            f.write(",".join(_fmt(vals)) + "\n")
    return path


def read_markers_csv(path: PathLike, *, units: str | None = None) -> MarkerData:
    """Markers from a CSV ``time,S_x,S_y,E_x,E_y,…``; positions in ``units`` (default:
    the header's ``units=``, else metres), returned in metres."""
    tab = read_csv_table(path)
    unit = _resolve_units(path, tab.meta.get("units"), tab.meta_lines.get("units"), units)
    scale = length_factor(unit, file=path, line=tab.meta_lines.get("units"))
    pairs: dict[str, dict[str, np.ndarray]] = {}
    for name, values in tab.columns.items():
        m = re.fullmatch(r"(.+)_([xyXY])", name)
        if not m:
            raise MotionError(
                "expected marker columns named <marker>_x and <marker>_y",
                file=path,
                line=tab.header_line,
                column=name,
            )
        pairs.setdefault(m.group(1), {})[m.group(2).lower()] = values * scale
    for marker, xy in pairs.items():
        for axis in "xy":
            if axis not in xy:
                raise MotionError(
                    f"marker '{marker}' has no {axis} column (expected {marker}_x and {marker}_y)",
                    file=path,
                    line=tab.header_line,
                    column=f"{marker}_{axis}",
                )
    return MarkerData(
        t=tab.t,
        markers={n: np.column_stack([xy["x"], xy["y"]]) for n, xy in pairs.items()},
        synthetic=_flag_meta(tab, "synthetic"),
        source=str(path),
        notes=tab.meta.get("notes", ""),
    )


def read_angles_csv(
    path: PathLike,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping | None = None,
) -> AngleData:
    """Angles from a CSV ``time,S,E`` (joint names: relative θ; segment names: absolute
    φ), in degrees or radians as its ``# inDegrees=yes|no`` header line says (or, without
    one, as ``in_degrees`` says); ``names`` maps other column names to joints
    (:func:`~symbio.motion.formats.angles.angles_from_table`)."""
    return angles_from_table(
        read_csv_table(path), model, in_degrees=in_degrees, kind=kind, ignore=ignore,
        names=names,
    )
