"""Raw motion data as read from files (or made up): marker trajectories and joint angles.

Both carry ``synthetic`` (True for made-up data — the synthetic task stands in for the
recording of seed 004, which is not available), ``source`` (a file name or a description)
and ``notes`` (free text, written into the header of every file they are saved to).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from symbio.geometry.tree import absolute_from_relative
from symbio.model import Model
from symbio.motion.errors import MotionError


def check_time(
    t: np.ndarray, source: str = "", *, lines: Sequence[int] | None = None
) -> np.ndarray:
    """``t`` as a float array, finite and strictly increasing, else :class:`MotionError`
    naming the first offending sample (and its file line, when ``lines[k]`` gives the
    line of sample k)."""
    t = np.asarray(t, float)
    if t.ndim != 1 or t.size < 2:
        raise MotionError(f"expected at least two time samples, got shape {t.shape}", file=source)

    def line(k: int) -> int | None:
        return None if lines is None else int(lines[k])

    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        k = int(bad[0])
        raise MotionError(
            f"time sample {k} is {float(t[k])}", file=source, column="time", line=line(k)
        )
    step = np.diff(t)
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise MotionError(
            f"time must increase strictly: sample {k} has t = {float(t[k])!r} after "
            f"{float(t[k - 1])!r}",
            file=source,
            column="time",
            line=line(k),
        )
    return t


@dataclass
class MarkerData:
    """Planar marker trajectories: ``t`` (K,) [s] and ``markers`` name → (K, 2) global
    positions [m] in the model's x–y plane."""

    t: np.ndarray
    markers: dict[str, np.ndarray]
    synthetic: bool = False
    source: str = ""
    notes: str = ""

    def __post_init__(self) -> None:
        self.t = check_time(self.t, self.source)
        K = self.t.size
        clean: dict[str, np.ndarray] = {}
        for name, xy in self.markers.items():
            xy = np.asarray(xy, float)
            if xy.shape != (K, 2):
                raise MotionError(
                    f"marker '{name}': expected shape ({K}, 2), got {xy.shape}", file=self.source
                )
            bad = np.argwhere(~np.isfinite(xy))
            if bad.size:
                k, c = (int(v) for v in bad[0])
                raise MotionError(
                    f"missing value (NaN) at t = {float(self.t[k])!r} (sample {k}); a marker "
                    "must be visible in every frame (fill gaps before loading)",
                    file=self.source,
                    column=f"{name}_{'xy'[c]}",
                )
            clean[name] = xy
        self.markers = clean

    @property
    def names(self) -> list[str]:
        return list(self.markers)

    @property
    def n_frames(self) -> int:
        return int(self.t.size)

    @property
    def rate(self) -> float:
        """Mean sampling rate [Hz] ((K − 1) / (t_K − t_1))."""
        return float((self.t.size - 1) / (self.t[-1] - self.t[0]))


@dataclass
class AngleData:
    """Angles over time: ``t`` (K,) and ``angles`` name → (K,) [rad], either ``relative``
    θ per joint name or ``absolute`` φ per segment name; ``support`` (K, 2) the support
    origin r_S [m] when known (None: the model's nominal ``support.position``).
    ``residuals`` (segment → (K,) RMS marker residual [m]) when the angles came from
    markers; ``in_degrees`` the angle unit the file declared (None: not read from a file),
    which :func:`symbio.motion.checks.check_motion` holds the values against."""

    t: np.ndarray
    angles: dict[str, np.ndarray]
    kind: Literal["relative", "absolute"]
    support: np.ndarray | None = None
    synthetic: bool = False
    source: str = ""
    notes: str = ""
    residuals: dict[str, np.ndarray] = field(default_factory=dict)
    in_degrees: bool | None = None
    #: the angles as the file wrote them [rad] where a joint's ``coordinates`` or ``--map``
    #: changed them (sign, offset); None: as in ``angles``
    written: dict[str, np.ndarray] | None = None
    #: velocities and accelerations the file carries (name → (rate, rate of rate) [rad/s,
    #: rad/s²]); with them the motion is taken exactly, not smoothed
    rates: dict[str, tuple[np.ndarray, np.ndarray]] | None = None
    #: the support origin's velocity and acceleration (K, 2) each, with ``rates``
    support_rates: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("relative", "absolute"):
            raise MotionError(f"kind must be 'relative' or 'absolute', got {self.kind!r}")
        self.t = check_time(self.t, self.source)
        K = self.t.size
        for name, v in list(self.angles.items()):
            v = np.asarray(v, float)
            if v.shape != (K,) or not np.all(np.isfinite(v)):
                raise MotionError(
                    f"expected {K} finite values, got shape {v.shape}",
                    file=self.source,
                    column=name,
                )
            self.angles[name] = v
        if self.support is not None:
            self.support = np.asarray(self.support, float)
            if self.support.shape != (K, 2) or not np.all(np.isfinite(self.support)):
                raise MotionError(
                    f"support trajectory: expected {K}×2 finite values", file=self.source
                )

    def absolute(self, model: Model) -> np.ndarray:
        """φ (K, n) in model segment order."""
        if self.kind == "absolute":
            names = [s.name for s in model.segments]
        else:
            names = [model.parent_joint(s.name).name for s in model.segments]
        missing = [n for n in names if n not in self.angles]
        if missing:
            raise MotionError(
                f"no {self.kind} angle for {', '.join(missing)} (model '{model.name}' needs "
                f"{', '.join(names)})",
                file=self.source,
                column=missing[0],
            )
        values = np.column_stack([self.angles[n] for n in names])
        return values if self.kind == "absolute" else absolute_from_relative(model, values)

    def absolute_rates(self, model: Model) -> tuple[np.ndarray, np.ndarray] | None:
        """(φ̇, φ̈) (K, n) in model segment order from the file's ``rates`` (the map from
        θ to φ is linear), or None without them."""
        if not self.rates:
            return None
        if self.kind == "absolute":
            names = [s.name for s in model.segments]
        else:
            names = [model.parent_joint(s.name).name for s in model.segments]
        out = []
        for i in (0, 1):
            values = np.column_stack([self.rates[n][i] for n in names])
            out.append(values if self.kind == "absolute"
                       else absolute_from_relative(model, values))
        return out[0], out[1]
