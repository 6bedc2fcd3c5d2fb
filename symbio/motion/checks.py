"""Checks of a motion against its model, before it is solved: joint ranges and angle units.

A motion that leaves a joint's ``range`` is solved with moment-arm polynomials and paths
outside the angles they were fitted to (extrapolated, silently wrong forces); angles in
radians in a file that says ``inDegrees=yes`` are 57.3 times too small, and forces are
wrong without a sign. :func:`check_motion` stops at either (a :class:`MotionError` naming
the joint or column, the frame, its time and the range or rule), or, with
``allow_out_of_range=True`` (``symbio solve --allow-out-of-range``), warns and goes on.

The unit rules (applied to the numbers as the file writes them):

- ``inDegrees=yes`` but every angle of every column lies within ±π (and not all are 0):
  in degrees, that is a motion that never leaves ±3.2° at any joint; radians look so.
- ``inDegrees=no`` but an angle beyond ±2π: a joint or segment angle in radians does not
  go round more than a full turn; degrees look so.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from symbio.geometry.tree import relative_from_absolute
from symbio.model import Model
from symbio.motion.data import AngleData
from symbio.motion.errors import MotionError

#: angles within this of a range end count as inside it (rounding of degrees → radians)
RANGE_TOLERANCE = 1e-9


class MotionWarning(UserWarning):
    """A motion used although it fails a check (``allow_out_of_range=True``)."""


def _deg(x: float) -> str:
    return f"{math.degrees(float(x)):.4g}°"


def _when(t: np.ndarray, k: int) -> str:
    return f"frame {k + 1} of {t.size} (t = {float(t[k]):.6g} s)"


def unit_problems(data: AngleData) -> list[tuple[str | None, str]]:
    """(column, message) for angle values that cannot be in the unit the file declared
    (see the module's rules); nothing when the unit was not read from a file."""
    if data.in_degrees is None or not data.angles:
        return []
    names = list(data.angles)
    as_read = data.written or data.angles  # before a coordinate's sign and offset
    written = np.column_stack(
        [np.rad2deg(as_read[n]) if data.in_degrees else as_read[n] for n in names]
    )
    size = np.abs(written)
    largest = float(size.max())
    if data.in_degrees and 0.0 < largest <= math.pi:
        return [
            (
                None,
                "the angles are read as degrees (inDegrees=yes), but every angle of columns "
                f"{', '.join(names)} lies within ±π (largest |value| {largest:.4g}): "
                "in degrees that would be a "
                "motion within ±3.2° of zero at every joint; these look like radians (write "
                "inDegrees=no)",
            )
        ]
    if not data.in_degrees and largest > 2 * math.pi:
        k, c = (int(i) for i in np.unravel_index(int(np.argmax(size)), size.shape))
        return [
            (
                names[c],
                "the angles are read as radians (inDegrees=no), but the angle is "
                f"{float(written[k, c]):.6g} in {_when(data.t, k)}: beyond a full turn "
                "(±2π = ±6.283 rad), which no "
                "joint or segment angle in radians reaches; these look like degrees (write "
                "inDegrees=yes)",
            )
        ]
    return []


def range_problems(model: Model, data: AngleData) -> list[tuple[None, str]]:
    """(joint, message) for each joint whose angle θ leaves its ``range`` in ``data``:
    the first frame outside, its time, the value and the range, and how many frames."""
    phi = data.absolute(model)
    theta = relative_from_absolute(model, phi)
    joints = [model.parent_joint(s.name) for s in model.segments]
    out = []
    for i, joint in enumerate(joints):
        lo, hi = joint.range
        v = theta[:, i]
        bad = np.flatnonzero((v < lo - RANGE_TOLERANCE) | (v > hi + RANGE_TOLERANCE))
        if not bad.size:
            continue
        k = int(bad[0])
        extreme = float(v.min()) if v.min() < lo - RANGE_TOLERANCE else float(v.max())
        out.append(
            (
                None,
                f"joint '{joint.name}' is at {_deg(v[k])} in {_when(data.t, k)}, outside its "
                f"range {_deg(lo)} to {_deg(hi)} (model '{model.name}'; {bad.size} of "
                f"{v.size} frames are outside, up to {_deg(extreme)}): its moment arms and "
                "paths hold only inside the range",
            )
        )
    return out


def check_motion(model: Model, data: AngleData, *, allow_out_of_range: bool = False) -> None:
    """Raise a :class:`MotionError` for the first problem of :func:`unit_problems` and
    :func:`range_problems`; with ``allow_out_of_range``, warn (:class:`MotionWarning`)
    about each instead."""
    problems = [*unit_problems(data), *range_problems(model, data)]
    if not problems:
        return
    if not allow_out_of_range:
        column, message = problems[0]
        more = f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""
        raise MotionError(
            message + more + "; to solve it anyway, allow it (symbio solve "
            "--allow-out-of-range, or allow_out_of_range=True)",
            file=data.source,
            column=column,
        )
    for column, message in problems:
        where = f"{data.source}: " if data.source else ""
        col = f"column '{column}': " if column else ""
        warnings.warn(f"{where}{col}{message}", MotionWarning, stacklevel=3)
