"""Readers and writers of motion files: markers (CSV, TRC, C3D) and angles (CSV, .mot/.sto).

Every reader error is a :class:`MotionError` naming the file, the column and/or line and
what was expected. Unlike OpenSim, which ignores a .sto column that matches no coordinate
(with only a warning) and trusts whatever ``inDegrees`` says, the angle readers reject
unknown columns (name them in ``ignore`` to skip them) and need ``inDegrees`` stated —
in the header, or by the caller when the header has none (../shared/DESIGN.md, "Known
behaviour").

File formats written here (and read back):

- marker CSV: ``# key=value`` header lines (``units``, ``synthetic``, ``source``,
  ``notes``), then ``time,S_x,S_y,E_x,E_y,…``;
- angle CSV: ``# key=value`` header lines (``inDegrees``, …), then ``time,S,E[,S0_x,S0_y]``
  — columns named after joints (relative θ) or after segments (absolute φ), optionally
  the support origin ``<support>_x``, ``<support>_y`` [m];
- OpenSim .sto/.mot: ``name``, ``version=1``, ``nRows``, ``nColumns``, ``inDegrees``,
  ``key=value`` notes, ``endheader``, tab-separated ``time`` and coordinate columns;
- TRC (OpenSim marker file): the notes follow the file name on the first line;
- C3D (with ``ezc3d``, ``pip install symbio[c3d]``): notes in parameter SYMBIO:NOTES.
"""

from __future__ import annotations

import csv
import math
import re
import textwrap
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from symbio.model import Model
from symbio.model.units import registry
from symbio.motion.data import AngleData, MarkerData, check_time
from symbio.motion.errors import MotionError

PathLike = str | Path
Axes = tuple[str, str]

# -- small helpers -----------------------------------------------------------------------------


def _lines(path: PathLike) -> list[str]:
    try:
        return Path(path).read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise MotionError("no such file", file=path) from None
    except UnicodeDecodeError as exc:
        raise MotionError(f"not a UTF-8 text file ({exc.reason})", file=path) from None


def _one_line(text: str) -> str:
    return " | ".join(part.strip() for part in str(text).splitlines() if part.strip())


def _yes_no(value: str, *, file: PathLike, line: int | None, key: str) -> bool:
    v = value.strip().lower()
    if v in ("yes", "no"):
        return v == "yes"
    raise MotionError(f"{key} must be 'yes' or 'no', got {value.strip()!r}", file=file, line=line)


def length_factor(units: str, *, file: PathLike = "", line: int | None = None) -> float:
    """Metres per ``units`` (``"mm"``, ``"m"``, ``"cm"``, …), with pint."""
    ureg = registry()
    try:
        q = ureg.Quantity(1.0, units.strip())
        return float(q.to("m").magnitude)
    except Exception:
        raise MotionError(
            f"units must be a length such as 'm' or 'mm', got {units!r}", file=file, line=line
        ) from None


def _fmt(values: Iterable[float]) -> list[str]:
    return [repr(float(v)) for v in values]


def _number(text: str, *, file: PathLike, line: int, column: str) -> float:
    text = text.strip()
    if not text:
        raise MotionError("missing value (empty field)", file=file, line=line, column=column)
    try:
        v = float(text)
    except ValueError:
        raise MotionError(
            f"expected a number, got {text!r}", file=file, line=line, column=column
        ) from None
    if not math.isfinite(v):
        raise MotionError(
            f"missing value ({text}); every frame needs a finite value",
            file=file,
            line=line,
            column=column,
        )
    return v


def _rows(path: PathLike, rows: list[tuple[int, list[str]]], columns: list[str]) -> np.ndarray:
    """Parse ``rows`` (line number, fields) into a (K, len(columns)) float array."""
    if not rows:
        raise MotionError(
            f"no data rows after the header (columns {', '.join(columns)})", file=path
        )
    out = np.empty((len(rows), len(columns)))
    for k, (line, fields) in enumerate(rows):
        if len(fields) != len(columns):
            raise MotionError(
                f"expected {len(columns)} fields ({', '.join(columns)}), got {len(fields)}",
                file=path,
                line=line,
            )
        for c, (name, text) in enumerate(zip(columns, fields, strict=True)):
            out[k, c] = _number(text, file=path, line=line, column=name)
    return out


@dataclass
class Table:
    """A column file as written: ``t`` and raw ``columns`` (values as in the file, no unit
    conversion), header ``meta`` key → value (and ``meta_lines`` key → line number), the
    line of the column labels and of the first data row."""

    path: str
    t: np.ndarray
    columns: dict[str, np.ndarray]
    meta: dict[str, str] = field(default_factory=dict)
    meta_lines: dict[str, int] = field(default_factory=dict)
    name: str = ""
    header_line: int = 0
    first_data_line: int = 0


def _table(
    path: PathLike,
    labels: list[str],
    label_line: int,
    rows: list[tuple[int, list[str]]],
    meta,
    meta_lines,
    name="",
) -> Table:
    labels = [c.strip() for c in labels]
    if not labels or labels[0].lower() != "time":
        raise MotionError(
            f"the first column must be 'time', got {labels[0] if labels else 'nothing'!r}",
            file=path,
            line=label_line,
            column=labels[0] if labels else None,
        )
    seen: set[str] = set()
    for c in labels:
        if c in seen or not c:
            raise MotionError(
                "duplicate or empty column label", file=path, line=label_line, column=c
            )
        seen.add(c)
    data = _rows(path, rows, labels)
    t = check_time(data[:, 0], str(path), lines=[r[0] for r in rows])
    cols = {c: data[:, i] for i, c in enumerate(labels[1:], start=1)}
    return Table(str(path), t, cols, meta, meta_lines, name, label_line, rows[0][0])


# -- CSV ---------------------------------------------------------------------------------------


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
    rows = [
        (n + 1, next(csv.reader([text])))
        for n, text in enumerate(lines[k + 1 :], start=k + 1)
        if text.strip()
    ]
    return _table(path, labels, k + 1, rows, meta, meta_lines)


def _meta_lines(meta: Mapping[str, object]) -> list[str]:
    return [f"{key}={_one_line(value)}" for key, value in meta.items() if value not in (None, "")]


def _convert_columns(
    columns: Mapping[str, np.ndarray], in_degrees: bool, linear: Iterable[str], K: int
) -> dict[str, np.ndarray]:
    linear = set(linear)
    out = {}
    for name, v in columns.items():
        v = np.asarray(v, float)
        if v.shape != (K,):
            raise ValueError(f"column {name!r}: expected {K} values, got shape {v.shape}")
        out[name] = np.rad2deg(v) if in_degrees and name not in linear else v
    return out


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
    with path.open("w", encoding="utf-8", newline="") as f:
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
    with path.open("w", encoding="utf-8", newline="") as f:
        f.write("# symbio marker data\n")
        f.writelines(f"# {h}\n" for h in head)
        f.write(",".join(["time", *(f"{n}_{a}" for n in data.markers for a in "xy")]) + "\n")
        for k in range(data.n_frames):
            vals = [data.t[k]]
            for xy in data.markers.values():
                vals += list(xy[k] * scale)
            f.write(",".join(_fmt(vals)) + "\n")
    return path


def _resolve_units(
    path: PathLike, header: str | None, line: int | None, requested: str | None
) -> str:
    if requested is not None and header is not None:
        if length_factor(requested, file=path) != length_factor(header, file=path, line=line):
            raise MotionError(
                f"the file says units={header!r} but units={requested!r} was requested",
                file=path,
                line=line,
            )
    return requested or header or "m"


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


def _flag_meta(tab: Table, key: str) -> bool:
    if key not in tab.meta:
        return False
    return _yes_no(tab.meta[key], file=tab.path, line=tab.meta_lines[key], key=key)


# -- angles: column resolution -----------------------------------------------------------------

_OPENSIM_VALUE = re.compile(r"/jointset/[^/]+/([^/]+)/value")


def _degrees(tab: Table, in_degrees: bool | None) -> bool:
    line = tab.meta_lines.get("inDegrees")
    header = None
    if "inDegrees" in tab.meta:
        header = _yes_no(tab.meta["inDegrees"], file=tab.path, line=line, key="inDegrees")
    if header is None and in_degrees is None:
        raise MotionError(
            "the header has no inDegrees=yes|no line; say which by passing in_degrees= "
            "(a wrong guess silently scales angles by 57.3)",
            file=tab.path,
        )
    if header is not None and in_degrees is not None and header != in_degrees:
        raise MotionError(
            f"the header says inDegrees={'yes' if header else 'no'} but in_degrees={in_degrees} "
            "was requested",
            file=tab.path,
            line=line,
        )
    return header if header is not None else bool(in_degrees)


def angles_from_table(
    tab: Table,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
) -> AngleData:
    """Resolve a table's columns against ``model``: joint names (or OpenSim
    ``/jointset/<joint>/<coordinate>/value`` with the coordinate named after the joint) are
    relative angles θ, segment names absolute angles φ, ``<support>_x``/``<support>_y`` the
    support origin [m]. Any other column is an error unless listed in ``ignore``."""
    deg = _degrees(tab, in_degrees)
    joints = [model.parent_joint(s.name).name for s in model.segments]
    segments = [s.name for s in model.segments]
    sup = model.support.name
    support_cols = (f"{sup}_x", f"{sup}_y")
    ignore = set(ignore)
    found: dict[str, dict[str, np.ndarray]] = {"relative": {}, "absolute": {}}
    support: dict[str, np.ndarray] = {}
    unknown: list[str] = []
    for col, values in tab.columns.items():
        if col in ignore:
            continue
        m = _OPENSIM_VALUE.fullmatch(col)
        name = m.group(1) if m else col
        is_joint, is_segment = name in joints, name in segments
        if name in support_cols:
            support[name] = values
        elif is_joint and (kind == "relative" or (kind is None and not is_segment)):
            found["relative"][name] = values
        elif is_segment and (kind == "absolute" or (kind is None and not is_joint)):
            found["absolute"][name] = values
        elif is_joint and is_segment:
            raise MotionError(
                f"'{name}' names both a joint and a segment; pass kind='relative' or 'absolute'",
                file=tab.path,
                line=tab.header_line,
                column=col,
            )
        else:
            unknown.append(col)
    expected = {"relative": joints, "absolute": segments}
    if unknown:
        want = expected[kind] if kind else joints + segments
        raise MotionError(
            f"unknown column(s) {', '.join(repr(c) for c in unknown)} (OpenSim would ignore "
            f"them silently); expected joint names {joints} (relative angles) or segment names "
            f"{segments} (absolute angles) of model '{model.name}', {list(support_cols)} for the "
            f"support [m], or list them in ignore=; accepted here: {want}",
            file=tab.path,
            line=tab.header_line,
            column=unknown[0],
        )
    if found["relative"] and found["absolute"]:
        raise MotionError(
            f"mixes relative angles (joints {list(found['relative'])}) and absolute angles "
            f"(segments {list(found['absolute'])}); use one kind",
            file=tab.path,
            line=tab.header_line,
        )
    which = kind or ("absolute" if found["absolute"] else "relative")
    missing = [n for n in expected[which] if n not in found[which]]
    if missing:
        raise MotionError(
            f"no column for {which} angle(s) {missing}; model '{model.name}' needs "
            f"{expected[which]} ({'joints' if which == 'relative' else 'segments'})",
            file=tab.path,
            line=tab.header_line,
            column=missing[0],
        )
    if len(support) == 1:
        have = next(iter(support))
        other = support_cols[1] if have == support_cols[0] else support_cols[0]
        raise MotionError(
            f"support column {have} without {other}",
            file=tab.path,
            line=tab.header_line,
            column=other,
        )
    angles = {n: (np.deg2rad(v) if deg else v) for n, v in found[which].items()}
    notes = tab.meta.get("notes", "")
    r_S = np.column_stack([support[c] for c in support_cols]) if support else None
    if r_S is None and model.support.motion == "prescribed":
        held = f"support held at its nominal position (no {support_cols[0]}/{support_cols[1]})"
        notes = "; ".join(p for p in (notes, held) if p)
    return AngleData(
        t=tab.t,
        angles=angles,
        kind=which,
        support=r_S,
        synthetic=_flag_meta(tab, "synthetic"),
        source=tab.path,
        notes=notes,
    )


def read_angles_csv(
    path: PathLike,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
) -> AngleData:
    """Angles from a CSV ``time,S,E`` (joint names: relative θ; segment names: absolute
    φ), in degrees or radians as its ``# inDegrees=yes|no`` header line says (or, without
    one, as ``in_degrees`` says)."""
    return angles_from_table(
        read_csv_table(path), model, in_degrees=in_degrees, kind=kind, ignore=ignore
    )


# -- OpenSim .sto / .mot -----------------------------------------------------------------------


def read_sto_table(path: PathLike) -> Table:
    """An OpenSim .sto/.mot file as written (no unit conversion): header lines until
    ``endheader`` (the first line, when it has no ``=``, is the name; ``key=value`` lines
    are meta; old .mot ``datacolumns``/``datarows``/``range`` lines are accepted), then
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
            raise MotionError(
                f"unexpected header line {s!r} (expected key=value)", file=path, line=k + 1
            )
    k = end + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    if k == len(lines):
        raise MotionError("no column labels after 'endheader'", file=path, line=end + 1)

    def split(s: str) -> list[str]:
        return s.split("\t") if "\t" in s else s.split()

    labels = split(lines[k].rstrip())
    rows = [
        (n + 1, split(s.strip())) for n, s in enumerate(lines[k + 1 :], start=k + 1) if s.strip()
    ]
    tab = _table(path, labels, k + 1, rows, meta, meta_lines, name)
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
) -> AngleData:
    """Angles from an OpenSim .mot/.sto: columns named after joints (OpenSim coordinates
    are relative, θ = φ_child − φ_parent) or segments; ``inDegrees=yes|no`` honoured (a
    missing line needs ``in_degrees``); unknown columns are an error (see module doc)."""
    return angles_from_table(
        read_sto_table(path), model, in_degrees=in_degrees, kind=kind, ignore=ignore
    )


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
    head = [
        _one_line(name) or "symbio",
        "version=1",
        f"nRows={t.size}",
        f"nColumns={len(cols) + 1}",
        f"inDegrees={'yes' if in_degrees else 'no'}",
        *_meta_lines(
            {
                "synthetic": "yes" if synthetic else "",
                "source": source,
                "notes": notes,
            }
        ),
        "endheader",
    ]
    path = Path(path)
    with path.open("w", encoding="utf-8", newline="") as f:
        f.writelines(h + "\n" for h in head)
        f.write("\t".join(["time", *cols]) + "\n")
        for k in range(t.size):
            f.write("\t".join(_fmt([t[k], *(v[k] for v in cols.values())])) + "\n")
    return path


# -- TRC ---------------------------------------------------------------------------------------

_AXES = "XYZ"


def _axis(spec: str, *, file: PathLike = "") -> tuple[int, float]:
    s = spec.strip().upper()
    sign = -1.0 if s.startswith("-") else 1.0
    s = s.lstrip("+-")
    if s not in _AXES or not s:
        raise MotionError(
            f"an axis must be X, Y or Z (optionally signed, '-Z'), got {spec!r}", file=file
        )
    return _AXES.index(s), sign


def _axes(axes: Axes, file: PathLike = "") -> tuple[tuple[int, float], tuple[int, float]]:
    if len(axes) != 2:
        raise MotionError(f"axes must name two axes (model x, model y), got {axes!r}", file=file)
    a, b = _axis(axes[0], file=file), _axis(axes[1], file=file)
    if a[0] == b[0]:
        raise MotionError(f"axes must be two different axes, got {axes!r}", file=file)
    return a, b


def _count(text: str) -> int | None:
    try:
        return int(float(text))
    except ValueError:
        return None


def write_trc(
    path: PathLike, data: MarkerData, *, units: str = "mm", axes: Axes = ("X", "Y")
) -> Path:
    """Write an OpenSim TRC marker file (model x, y go to the ``axes`` columns; the third
    axis is 0). The notes follow the file name on the first line."""
    (ix, sx), (iy, sy) = _axes(axes, path)
    scale = 1.0 / length_factor(units)
    path = Path(path)
    names = list(data.markers)
    rate = f"{data.rate:.10g}"
    K = data.n_frames
    first = ["PathFileType", "4", "(X/Y/Z)", path.name]
    if data.notes:
        first.append(_one_line(data.notes).replace("\t", " "))
    lines = [
        "\t".join(first),
        "\t".join(
            [
                "DataRate",
                "CameraRate",
                "NumFrames",
                "NumMarkers",
                "Units",
                "OrigDataRate",
                "OrigDataStartFrame",
                "OrigNumFrames",
            ]
        ),
        "\t".join([rate, rate, str(K), str(len(names)), units, rate, "1", str(K)]),
        "\t".join(["Frame#", "Time", *(f"{n}\t\t" for n in names)]).rstrip("\t"),
        "\t".join(["", "", *(f"{a}{i}" for i in range(1, len(names) + 1) for a in _AXES)]),
        "",
    ]
    for k in range(K):
        vals: list[float] = []
        for n in names:
            xyz = [0.0, 0.0, 0.0]
            xyz[ix] = sx * data.markers[n][k, 0] * scale
            xyz[iy] = sy * data.markers[n][k, 1] * scale
            vals += xyz
        lines.append("\t".join([str(k + 1), *_fmt([data.t[k], *vals])]))
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def read_trc(path: PathLike, *, axes: Axes = ("X", "Y"), units: str | None = None) -> MarkerData:
    """Markers from an OpenSim TRC file: model x and y are the TRC ``axes`` (default X
    and Y, OpenSim's sagittal plane; a sign flips one, e.g. ``("-Z", "Y")``), positions in
    the header's Units (``units`` must agree if given), returned in metres."""
    (ix, sx), (iy, sy) = _axes(axes, path)
    lines = _lines(path)
    if not lines or not lines[0].startswith("PathFileType"):
        raise MotionError("expected a TRC file starting with 'PathFileType'", file=path, line=1)
    if len(lines) < 5:
        raise MotionError("truncated TRC header (expected 5 header lines)", file=path)
    first = lines[0].split("\t")
    notes = "\t".join(first[4:]).strip()
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    header = {k.strip(): v.strip() for k, v in zip(keys, values, strict=False)}
    if "Units" not in header:
        raise MotionError("no Units in the TRC header (expected e.g. 'mm')", file=path, line=2)
    unit = _resolve_units(path, header["Units"], 3, units)
    scale = length_factor(unit, file=path, line=3)
    names = [s.strip() for s in lines[3].split("\t")[2:] if s.strip()]
    label = lines[3].split("\t")[:2]
    if [s.strip() for s in label] != ["Frame#", "Time"] or not names:
        raise MotionError("expected 'Frame#', 'Time' and marker names", file=path, line=4)
    if "NumMarkers" in header and _count(header["NumMarkers"]) != len(names):
        raise MotionError(
            f"NumMarkers={header['NumMarkers']} but line 4 names {len(names)} "
            f"markers ({', '.join(names)})",
            file=path,
            line=3,
        )
    comps = [s.strip() for s in lines[4].split("\t") if s.strip()]
    expected = [f"{a}{i}" for i in range(1, len(names) + 1) for a in _AXES]
    if comps and comps != expected:
        raise MotionError(
            f"expected axis labels {' '.join(expected[:6])}…, got {' '.join(comps[:6])}…",
            file=path,
            line=5,
        )
    columns = ["Frame#", "time"] + [f"{n} ({a}{i})" for i, n in enumerate(names, 1) for a in _AXES]
    rows = []
    for n, text in enumerate(lines[5:], start=6):
        if not text.strip():
            continue
        fields = text.split("\t") if "\t" in text else text.split()
        while len(fields) > len(columns) and not fields[-1].strip():
            fields.pop()  # trailing tabs
        fields += [""] * (len(columns) - len(fields))  # missing trailing markers → empty
        rows.append((n, fields))
    data = _rows(path, rows, columns)
    if "NumFrames" in header and _count(header["NumFrames"]) != len(rows):
        raise MotionError(
            f"NumFrames={header['NumFrames']} but the file has {len(rows)} rows", file=path, line=3
        )
    t = check_time(data[:, 1], str(path), lines=[r[0] for r in rows])
    markers = {}
    for i, n in enumerate(names):
        xyz = data[:, 2 + 3 * i : 5 + 3 * i] * scale
        markers[n] = np.column_stack([sx * xyz[:, ix], sy * xyz[:, iy]])
    return MarkerData(
        t, markers, synthetic=notes.startswith("SYNTHETIC"), source=str(path), notes=notes
    )


# -- C3D (optional: ezc3d) ---------------------------------------------------------------------


def _ezc3d():
    try:
        import ezc3d
    except ImportError:
        raise MotionError(
            "reading or writing C3D files needs the optional dependency ezc3d: "
            "install symbio[c3d] (pip install 'symbio[c3d]')"
        ) from None
    return ezc3d


def write_c3d(
    path: PathLike, data: MarkerData, *, units: str = "mm", axes: Axes = ("X", "Y")
) -> Path:
    """Write a C3D file (ezc3d; single precision, so ~1e-7 relative); the rate is
    (K − 1)/(t_K − t₁), the start time and notes go to parameters SYMBIO:T0, SYMBIO:NOTES."""
    ezc3d = _ezc3d()
    (ix, sx), (iy, sy) = _axes(axes, path)
    scale = 1.0 / length_factor(units)
    c = ezc3d.c3d()
    names = list(data.markers)
    c["parameters"]["POINT"]["RATE"]["value"] = [data.rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = tuple(names)
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    pts = np.zeros((4, len(names), data.n_frames))
    pts[3] = 1.0
    for i, n in enumerate(names):
        pts[ix, i] = sx * data.markers[n][:, 0] * scale
        pts[iy, i] = sy * data.markers[n][:, 1] * scale
    c["data"]["points"] = pts
    # C3D strings hold at most 255 characters: store the notes as lines of words
    lines = textwrap.wrap(_one_line(data.notes), 200, break_on_hyphens=False) or [" "]
    c.add_parameter("SYMBIO", "NOTES", lines)
    c.add_parameter("SYMBIO", "SYNTHETIC", [1 if data.synthetic else 0])
    c.add_parameter("SYMBIO", "T0", [float(data.t[0])])
    c.write(str(path))
    return Path(path)


def read_c3d(path: PathLike, *, axes: Axes = ("X", "Y"), units: str | None = None) -> MarkerData:
    """Markers from a C3D file (needs ezc3d: ``pip install symbio[c3d]``): labels from
    POINT:LABELS (a ``subject:`` prefix is dropped), units from POINT:UNITS (``units``
    must agree if given), times t₀ + k / POINT:RATE; model x, y are the C3D ``axes``."""
    ezc3d = _ezc3d()
    (ix, sx), (iy, sy) = _axes(axes, path)
    if not Path(path).exists():
        raise MotionError("no such file", file=path)
    try:
        c = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError/IOError
        raise MotionError(f"cannot read C3D: {exc}", file=path) from None
    point = c["parameters"]["POINT"]
    labels = [str(s).split(":")[-1].strip() for s in point["LABELS"]["value"]]
    file_units = point["UNITS"]["value"][0] if len(point["UNITS"]["value"]) else None
    unit = _resolve_units(path, file_units, None, units)
    scale = length_factor(unit, file=path)
    rate = float(np.asarray(point["RATE"]["value"]).ravel()[0])
    if not rate > 0:
        raise MotionError(f"POINT:RATE must be positive, got {rate}", file=path, column="RATE")
    pts = np.asarray(c["data"]["points"], float)
    t0 = 0.0
    sym = c["parameters"].get("SYMBIO", {})
    if "T0" in sym:
        t0 = float(np.asarray(sym["T0"]["value"]).ravel()[0])
    t = t0 + np.arange(pts.shape[2]) / rate
    markers = {}
    for i, n in enumerate(labels):
        xy = np.column_stack([sx * pts[ix, i], sy * pts[iy, i]]) * scale
        bad = np.flatnonzero(~np.all(np.isfinite(xy), axis=1))
        if bad.size:
            raise MotionError(
                f"missing value (NaN) in frame {int(bad[0]) + 1} (t = "
                f"{t[bad[0]]:g} s): fill marker gaps before loading",
                file=path,
                column=n,
            )
        markers[n] = xy
    notes = (
        " ".join(str(v).strip() for v in sym["NOTES"]["value"]).strip() if "NOTES" in sym else ""
    )
    synthetic = "SYNTHETIC" in sym and bool(np.asarray(sym["SYNTHETIC"]["value"]).ravel()[0])
    return MarkerData(t, markers, synthetic=synthetic, source=str(path), notes=notes)


# -- dispatch ----------------------------------------------------------------------------------

MARKER_SUFFIXES = (".csv", ".trc", ".c3d")
ANGLE_SUFFIXES = (".csv", ".sto", ".mot")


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
) -> AngleData:
    """Angles from a .csv, .sto or .mot file (by suffix)."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        return read_angles_csv(path, model, in_degrees=in_degrees, kind=kind, ignore=ignore)
    if suffix in (".sto", ".mot"):
        return read_sto(path, model, in_degrees=in_degrees, kind=kind, ignore=ignore)
    raise MotionError(f"unknown angle file type {suffix!r} (expected {ANGLE_SUFFIXES})", file=path)


def csv_holds_markers(path: PathLike, model: Model) -> bool:
    """Whether a CSV holds marker columns (``<name>_x``/``<name>_y``, not the support's)
    rather than angles (columns named after joints or segments)."""
    tab_labels = []
    for text in _lines(path):
        if text.strip() and not text.lstrip().startswith("#"):
            tab_labels = [c.strip() for c in next(csv.reader([text]))][1:]
            break
    names = {j.name for j in model.joints} | {s.name for s in model.segments}
    return not any((_OPENSIM_VALUE.fullmatch(c) or c in names) for c in tab_labels)
