"""Helpers shared by the format modules: reading lines, parsing numbers and rows, the
:class:`Table` of a column file (CSV, .sto/.mot), header ``key=value`` lines, length units
(with pint) and the axes of the 3-D marker files (TRC, C3D)."""

from __future__ import annotations

import io
import math
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbio.model.inputs import InputFileError, check_input, read_input
from symbio.model.text import one_line
from symbio.model.units import check_unit_text, fast_factor, registry
from symbio.motion.data import check_time
from symbio.motion.errors import MotionError

PathLike = str | Path
Axes = tuple[str, str]


# -- bounds: what is read at most -------------------------------------------------------------
# (a motion is held in memory as a few numbers per frame, about 0.2 kB, and solved in chunks
# of symbio.solve.CHUNK_FRAMES frames: symbio solve keeps one chunk at a time)

#: the most frames (time samples) a motion file may hold
MAX_FRAMES = 2_000_000
#: the most columns a motion file may hold (time included; a marker has 2 or 3)
MAX_COLUMNS = 1_000
#: the largest text motion file read (CSV, TRC, .sto/.mot)
MAX_TEXT_BYTES = 128_000_000
#: the largest C3D file read
MAX_C3D_BYTES = 512_000_000
#: header lines allowed besides the frames
_HEADER_LINES = 10_000


def check_frames(
    n: int, *, file: PathLike, line: int | None = None, what: str = "frames"
) -> None:
    """A :class:`MotionError` when ``n`` frames are more than :data:`MAX_FRAMES`."""
    if n > MAX_FRAMES:
        raise MotionError(
            f"{n} {what}: at most {MAX_FRAMES} frames are read (the motion is held in "
            "memory); split the recording into shorter files",
            file=file,
            line=line,
        )


def check_columns(n: int, *, file: PathLike, line: int | None = None) -> None:
    """A :class:`MotionError` when ``n`` columns are more than :data:`MAX_COLUMNS`."""
    if n > MAX_COLUMNS:
        raise MotionError(
            f"{n} columns: at most {MAX_COLUMNS} columns are read", file=file, line=line
        )


def read_motion_bytes(path: PathLike, max_bytes: int) -> bytes:
    """The bytes of a motion file: a regular file of at most ``max_bytes`` (not a FIFO or a
    device: they would block or never end), else a :class:`MotionError`."""
    return _motion_input(read_input, path, max_bytes)


def check_motion_file(path: PathLike, max_bytes: int) -> int:
    """The size of a motion file that a library opens itself (C3D): as
    :func:`read_motion_bytes`, without reading it."""
    return _motion_input(check_input, path, max_bytes)


def _motion_input(how, path: PathLike, max_bytes: int):
    try:
        return how(path, max_bytes, "motion file")
    except InputFileError as exc:
        raise MotionError(str(exc), file=path) from None
    except FileNotFoundError:
        raise MotionError("no such file", file=path) from None
    except IsADirectoryError:
        raise MotionError("is a directory, expected a motion file", file=path) from None
    except OSError as exc:
        raise MotionError(f"cannot read: {exc.strerror or exc}", file=path) from None


# -- lines, numbers, rows ----------------------------------------------------------------------


def _lines(path: PathLike) -> list[str]:
    data = read_motion_bytes(path, MAX_TEXT_BYTES)
    lines = data.count(b"\n")
    if lines > MAX_FRAMES + _HEADER_LINES:  # before splitting it into lines
        check_frames(lines, file=path, what="lines")
    try:
        return data.decode("utf-8").splitlines()
    except UnicodeDecodeError as exc:
        raise MotionError(f"not a UTF-8 text file ({exc.reason})", file=path) from None


def _one_line(text: str) -> str:
    """A header value on one line: lines joined by `` | ``, no tabs or other control
    characters (:func:`symbio.model.text.one_line`)."""
    return " | ".join(p for p in (one_line(part) for part in str(text).splitlines()) if p)


def _yes_no(value: str, *, file: PathLike, line: int | None, key: str) -> bool:
    v = value.strip().lower()
    if v in ("yes", "no"):
        return v == "yes"
    raise MotionError(f"{key} must be 'yes' or 'no', got {value.strip()!r}", file=file, line=line)


def length_factor(units: str, *, file: PathLike = "", line: int | None = None) -> float:
    """Metres per ``units`` (``"mm"``, ``"m"``, ``"cm"``, …), with pint (its factor of
    the plain units without loading it: :func:`symbio.model.units.fast_factor`)."""
    fast = fast_factor(units, "length")
    if fast is not None:
        return 1.0 * fast
    try:
        check_unit_text(units)  # before pint evaluates it (see symbio.model.units)
        ureg = registry()
        q = ureg.Quantity(1.0, units.strip())
        return float(q.to("m").magnitude)
    except Exception:  # a UnitError, or whatever pint raises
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
    check_columns(len(columns), file=path)
    check_frames(len(rows), file=path)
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


# -- tables ------------------------------------------------------------------------------------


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


def _fast_rows(body: list[str], n_columns: int, sep: str | None) -> np.ndarray | None:
    """The rows of a long column file's ``body`` lines parsed by NumPy's reader (in C,
    some 30× faster than field by field), or None when that reader does not accept them
    all as finite numbers in ``n_columns`` fields separated by ``sep`` (None: white space)
    or their times do not increase — then the field-by-field parser reads them and names
    the line and column at fault. The reader accepts a subset of what ``float`` does, so
    the numbers are the same either way."""
    if len(body) < FAST_FROM_ROWS:
        return None
    text = "\n".join(body)
    if sep is None and "\t" in text:  # white space, and a tab somewhere: line by line
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an empty body: the slow parser says so
            data = np.loadtxt(io.StringIO(text), delimiter=sep, ndmin=2, comments=None,
                              dtype=float)
    except ValueError:
        return None
    if (data.shape[0] == 0 or data.shape[1] != n_columns or not np.all(np.isfinite(data))
            or data.shape[0] < 2 or not np.all(np.diff(data[:, 0]) > 0)):
        return None
    return data


#: from this many data lines a column file is parsed by :func:`_fast_rows` first
FAST_FROM_ROWS = 200


def _body_table(
    path: PathLike,
    labels: list[str],
    label_line: int,
    body: list[str],
    split,
    sep: str | None,
    meta,
    meta_lines,
    name="",
) -> Table:
    """The :class:`Table` of a column file whose data lines ``body`` follow the label
    line ``label_line``: parsed by :func:`_fast_rows` when it can, else line by line
    (``split`` a stripped line into its fields) with exact errors."""
    labels = _check_labels(path, labels, label_line)
    check_columns(len(labels), file=path)
    data = _fast_rows(body, len(labels), sep)
    if data is None:
        rows = [(n + 1, split(s.strip())) for n, s in enumerate(body, start=label_line)
                if s.strip()]
        return _table(path, labels, label_line, rows, meta, meta_lines, name)
    check_frames(data.shape[0], file=path)
    first = label_line + 1 + next(i for i, s in enumerate(body) if s.strip())
    cols = {c: data[:, i] for i, c in enumerate(labels[1:], start=1)}
    return Table(str(path), data[:, 0].copy(), cols, meta, meta_lines, name, label_line, first)


def _check_labels(path: PathLike, labels: list[str], label_line: int) -> list[str]:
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
    return labels


def _table(
    path: PathLike,
    labels: list[str],
    label_line: int,
    rows: list[tuple[int, list[str]]],
    meta,
    meta_lines,
    name="",
) -> Table:
    labels = _check_labels(path, labels, label_line)
    data = _rows(path, rows, labels)
    t = check_time(data[:, 0], str(path), lines=[r[0] for r in rows])
    cols = {c: data[:, i] for i, c in enumerate(labels[1:], start=1)}
    return Table(str(path), t, cols, meta, meta_lines, name, label_line, rows[0][0])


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


def _flag_meta(tab: Table, key: str) -> bool:
    if key not in tab.meta:
        return False
    return _yes_no(tab.meta[key], file=tab.path, line=tab.meta_lines[key], key=key)


# -- axes of the 3-D marker files (TRC, C3D) ---------------------------------------------------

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
