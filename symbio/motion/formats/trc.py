"""TRC (OpenSim marker file) markers (read and written): the notes follow the file name on
the first line; model x, y are two of the TRC axes X, Y, Z (optionally signed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.atomic import write_text
from symbio.motion.data import MarkerData, check_time
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import (
    _AXES,
    Axes,
    PathLike,
    _axes,
    _fmt,
    _lines,
    _one_line,
    _resolve_units,
    _rows,
    length_factor,
)


def _count(text: str) -> int | None:
    try:
        return int(float(text))
    except (ValueError, OverflowError):  # 'inf' too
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
    write_text(path, "\n".join(lines) + "\n")  # whole or not at all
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
