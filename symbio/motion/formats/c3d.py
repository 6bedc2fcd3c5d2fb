"""C3D markers (read and written) with the optional ``ezc3d`` (``pip install symbio[c3d]``),
imported on first use: notes in parameter SYMBIO:NOTES (start time SYMBIO:T0, synthetic
flag SYMBIO:SYNTHETIC); model x, y are two of the C3D axes X, Y, Z (optionally signed)."""

from __future__ import annotations

import errno
import os
import struct
import textwrap
from pathlib import Path

import numpy as np

from symbio.atomic import replacing_path
from symbio.motion.data import MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import (
    MAX_C3D_BYTES,
    Axes,
    PathLike,
    _axes,
    _one_line,
    _resolve_units,
    check_columns,
    check_frames,
    check_motion_file,
    length_factor,
)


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
    with replacing_path(path, suffix=".c3d") as tmp:  # whole or not at all
        c.write(str(tmp))
        _check_written(ezc3d, tmp, path, len(names), data.n_frames)
    return Path(path)


def _check_written(ezc3d, tmp: Path, path: PathLike, n_markers: int, n_frames: int) -> None:
    """ezc3d reports no write error (a full disk leaves a short file): read the file back
    and raise an OSError naming ``path`` unless it holds every marker and frame."""
    try:
        shape = ezc3d.c3d(str(tmp))["data"]["points"].shape
    except Exception:  # ezc3d raises plain RuntimeError/IOError
        shape = None
    if shape is None or tuple(shape[1:]) != (n_markers, n_frames):
        raise OSError(
            errno.EIO, "the C3D file written is incomplete (disk full?)", os.fspath(path)
        )


def _header_frames(path: PathLike) -> tuple[int, int] | None:
    """(first, last) frame as the file's own header declares them (words 4 and 5 of the
    first 512-byte block, in the byte order of the processor named in the parameter
    section), or None when the header cannot be read (ezc3d then says why)."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(512)
            if len(head) < 10 or head[1] != 0x50 or head[0] < 1:
                return None
            fh.seek((head[0] - 1) * 512)
            params = fh.read(4)
    except OSError:
        return None
    if len(params) < 4:
        return None
    order = ">" if params[3] == 86 else "<"  # 84 Intel, 85 DEC (little-endian), 86 MIPS
    first, last = struct.unpack(order + "HH", head[6:10])
    if last == 0xFFFF:  # more frames than the header can count: POINT:FRAMES holds them
        return (1, 0xFFFF)
    return (first, last) if last >= first else None


def read_c3d(path: PathLike, *, axes: Axes = ("X", "Y"), units: str | None = None) -> MarkerData:
    """Markers from a C3D file (needs ezc3d: ``pip install symbio[c3d]``): labels from
    POINT:LABELS (a ``subject:`` prefix is dropped), units from POINT:UNITS (``units``
    must agree if given), times t₀ + k / POINT:RATE; model x, y are the C3D ``axes``."""
    ezc3d = _ezc3d()
    (ix, sx), (iy, sy) = _axes(axes, path)
    check_motion_file(path, MAX_C3D_BYTES)  # a regular file (not a FIFO, /dev/zero), not huge
    declared = _header_frames(path)
    if declared is not None:
        check_frames(declared[1] - declared[0] + 1, file=path)
    try:
        c = ezc3d.c3d(str(path))
    except Exception as exc:  # ezc3d raises plain RuntimeError/IOError
        raise MotionError(f"cannot read C3D: {exc}", file=path) from None
    try:
        return _markers(c, path, (ix, sx), (iy, sy), units, declared)
    except MotionError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, OverflowError) as exc:
        raise MotionError(
            f"malformed C3D parameters or data ({type(exc).__name__}: {exc})", file=path
        ) from None


def _markers(c, path, x_axis, y_axis, units, declared) -> MarkerData:
    (ix, sx), (iy, sy) = x_axis, y_axis
    point = c["parameters"]["POINT"]
    labels = [str(s).split(":")[-1].strip() for s in point["LABELS"]["value"]]
    file_units = point["UNITS"]["value"][0] if len(point["UNITS"]["value"]) else None
    unit = _resolve_units(path, file_units, None, units)
    scale = length_factor(unit, file=path)
    rate = float(np.asarray(point["RATE"]["value"]).ravel()[0])
    if not rate > 0:
        raise MotionError(f"POINT:RATE must be positive, got {rate}", file=path, column="RATE")
    pts = np.asarray(c["data"]["points"], float)
    check_columns(pts.shape[1] * 3 + 1, file=path)
    if declared is not None and pts.shape[2] != declared[1] - declared[0] + 1:
        # ezc3d reads what is there (and rewrites its header to match): a file cut short
        # would give fewer frames, solved as if that were the motion
        first, last = declared
        raise MotionError(
            f"truncated C3D file: its header declares {last - first + 1} frames "
            f"({first} to {last}) but the file holds data for {pts.shape[2]}",
            file=path,
        )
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
