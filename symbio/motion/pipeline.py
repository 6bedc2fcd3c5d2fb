"""From a motion file (or the synthetic task) to a :class:`Trajectory`:
read → angles (from markers) → smoothing (seed 004 §4) → trajectory in every coordinate set.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Literal

import numpy as np

from symbio.model import Model
from symbio.motion.checks import check_motion
from symbio.motion.data import AngleData, MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.io import (
    ANGLE_SUFFIXES,
    MARKER_SUFFIXES,
    Axes,
    PathLike,
    csv_holds_markers,
    read_angles,
    read_markers,
)
from symbio.motion.markers import angles_from_markers
from symbio.motion.smoothing import Output, Rate, Smoothing, Spline
from symbio.motion.synthetic import synthetic_task
from symbio.motion.trajectory import Trajectory, trajectory_from_angles

SYNTHETIC_OPTIONS = ("task", "duration", "rate", "frames", "noise_std", "seed", "profiles")


def trajectory_from_data(
    model: Model,
    data: MarkerData | AngleData,
    smoothing: Smoothing | None = None,
    *,
    support_from: Literal["marker", "fit"] = "marker",
    max_residual: float = 0.05,
    allow_out_of_range: bool = False,
    check: bool = True,
) -> Trajectory:
    """Angles from markers (if ``data`` are markers), then smoothing and the trajectory.

    The angles must stay inside the joints' ranges and look like the unit their file
    declared (:func:`symbio.motion.checks.check_motion`: a :class:`MotionError`, or with
    ``allow_out_of_range`` a warning; ``check=False``: the caller has checked)."""
    if isinstance(data, MarkerData):
        data = angles_from_markers(
            model, data, support_from=support_from, max_residual=max_residual
        )
    if check:
        check_motion(model, data, allow_out_of_range=allow_out_of_range)
    phi = data.absolute(model)
    r_S = data.support  # None: held at the nominal position (checked if the support is fixed)
    rates = data.absolute_rates(model)
    if rates is not None:  # the file's velocities and accelerations: exact, not smoothed
        s = smoothing or Smoothing()
        # (the frames: a file's own; load_motion's default refit does not apply to it, and
        # the command line says so when --frames is given: symbio.cli._load_motion)
        unused = [flag for flag, on in (
            ("--lowpass", s.lowpass is not None),
            ("--spline", s.spline != "cubic"),
            ("--frames", isinstance(s.output, Rate) or not isinstance(s.output, str)),
        ) if on]
        if unused:
            raise MotionError(
                "the file gives velocities and accelerations: the motion is used exactly, at "
                f"its own frames, without smoothing (leave out {', '.join(unused)}, or the "
                "rate columns with --ignore)",
                file=data.source,
            )
        r_S_d, r_S_dd = data.support_rates if data.support_rates is not None else (None, None)
        note = "exact: velocities and accelerations from the file, at its frames (no smoothing)"
        return trajectory_from_angles(
            model, data.t, phi, rates[0], rates[1], r_S=r_S, r_S_d=r_S_d, r_S_dd=r_S_dd,
            synthetic=data.synthetic, source=data.source,
            notes="; ".join(p for p in (data.notes, note) if p),
        )
    return trajectory_from_angles(
        model,
        data.t,
        phi,
        r_S=r_S,
        smoothing=smoothing,
        synthetic=data.synthetic,
        source=data.source,
        notes=data.notes,
    )


def load_motion(
    model: Model,
    source: PathLike | Literal["synthetic"],
    *,
    resample: int | None = 4,
    lowpass: float | None = None,
    order: int = 4,
    bc_type: str = "not-a-knot",
    output: Output | np.ndarray = "resampled",
    spline: Spline = "cubic",
    filter: str = "butterworth",
    units: str | None = None,
    axes: Axes = ("X", "Y"),
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping | None = None,
    support_from: Literal["marker", "fit"] = "marker",
    max_residual: float = 0.05,
    allow_out_of_range: bool = False,
    **synthetic_options,
) -> Trajectory:
    """The motion of ``model`` from ``source``: a marker file (.csv, .trc, .c3d), an angle
    file (.csv, .sto, .mot) or ``"synthetic"`` (:func:`symbio.motion.synthetic_task`, which
    takes ``task`` — one of the model's tasks, default its first —, ``duration``, ``rate``,
    ``frames``, ``noise_std``, ``seed``, ``profiles``).

    Markers give the absolute angles per segment (and the support motion); angles and
    support motion are smoothed with cubic splines (``spline="quintic"``: OpenSim's natural
    quintic splines) refit on ``resample``·K points
    (optionally after a zero-lag Butterworth ``lowpass`` [Hz] of ``order``, or with
    ``filter="opensim"`` OpenSim's own low-pass of its ID and SO tools) and evaluated
    at ``output`` (default: the K′ = resample·K points); θ and x follow exactly.

    The motion must stay inside the joints' ranges, and a file's angles must look like the
    unit it declares (``inDegrees``): else a :class:`MotionError` naming the joint, frame
    and range (or the rule), or with ``allow_out_of_range=True`` a warning
    (:mod:`symbio.motion.checks`).
    """
    smoothing = Smoothing(
        resample=resample, lowpass=lowpass, order=order, bc_type=bc_type, output=output,
        spline=spline, filter=filter,
    )
    unknown = sorted(set(synthetic_options) - set(SYNTHETIC_OPTIONS))
    if unknown:
        raise TypeError(f"load_motion() got unexpected keyword argument(s) {unknown}")
    check = True
    if isinstance(source, str) and source == "synthetic":
        data: MarkerData | AngleData = synthetic_task(model, **synthetic_options)
        if synthetic_options.get("noise_std"):
            # the task is checked, not its noise (which may cross a range end it reaches)
            clean = synthetic_task(model, **{**synthetic_options, "noise_std": 0.0})
            check_motion(model, angles_from_markers(model, clean, support_from=support_from),
                         allow_out_of_range=allow_out_of_range)
            check = False
    else:
        if synthetic_options:
            raise TypeError(
                f"{sorted(synthetic_options)} apply to source='synthetic' only, not a file"
            )
        path = Path(source)
        suffix = path.suffix.lower()
        if suffix in (".trc", ".c3d") or (
            suffix == ".csv" and csv_holds_markers(path, model, names or ())
        ):
            data = read_markers(path, units=units, axes=axes)
        elif suffix in ANGLE_SUFFIXES:
            data = read_angles(path, model, in_degrees=in_degrees, kind=kind, ignore=ignore,
                               names=names)
        else:
            raise MotionError(
                f"unknown motion file type {suffix!r}: expected markers "
                f"{MARKER_SUFFIXES} or angles {ANGLE_SUFFIXES}, or source='synthetic'",
                file=path,
            )
    return trajectory_from_data(
        model,
        data,
        smoothing,
        support_from=support_from,
        max_residual=max_residual,
        allow_out_of_range=allow_out_of_range,
        check=check,
    )


def save_trajectory(
    path: PathLike, trajectory: Trajectory, *, in_degrees: bool = True, rates: bool = False
) -> Path:
    """Write a trajectory's relative angles θ (one column per joint) and support origin
    (``<support>_x``, ``<support>_y`` [m]) to a .sto/.mot or .csv file, with its synthetic
    flag, source and notes in the header; :func:`load_motion` reads it back (smoothing
    it again). With ``rates`` also their velocities and accelerations (``<column>_d``,
    ``<column>_dd``), and the motion reads back exactly."""
    from symbio.motion.io import write_csv, write_sto

    path = Path(path)
    cx, cy = trajectory.model.support.columns
    columns = {n: trajectory.theta[:, i] for i, n in enumerate(trajectory.joint_names)}
    linear: tuple[str, ...] = (cx, cy)
    columns[linear[0]], columns[linear[1]] = trajectory.r_S[:, 0], trajectory.r_S[:, 1]
    if rates:
        for i, n in enumerate(trajectory.joint_names):
            columns[f"{n}_d"] = trajectory.theta_d[:, i]
            columns[f"{n}_dd"] = trajectory.theta_dd[:, i]
        for s, values in (("_d", trajectory.r_S_d), ("_dd", trajectory.r_S_dd)):
            for a, c in enumerate((cx, cy)):
                columns[f"{c}{s}"] = values[:, a]
                linear = (*linear, f"{c}{s}")
    meta = dict(
        linear=linear,
        notes=trajectory.notes,
        synthetic=trajectory.synthetic,
        source=trajectory.source,
    )
    if path.suffix.lower() in (".sto", ".mot"):
        name = trajectory.model_name or "symbio"
        return write_sto(path, trajectory.t, columns, in_degrees, name, **meta)
    if path.suffix.lower() == ".csv":
        return write_csv(path, trajectory.t, columns, in_degrees, **meta)
    raise MotionError(
        f"unknown trajectory file type {path.suffix!r} (expected .sto, .mot, .csv)", file=path
    )
