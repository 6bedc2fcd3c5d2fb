"""C3D markers (read and written) with the optional ``ezc3d`` (``pip install symbio[c3d]``),
imported on first use: notes in parameter SYMBIO:NOTES (start time SYMBIO:T0, synthetic
flag SYMBIO:SYNTHETIC); model x, y are two of the C3D axes X, Y, Z (optionally signed)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from symbio.motion.data import MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import (
    Axes,
    PathLike,
    _axes,
    _one_line,
    _resolve_units,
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
