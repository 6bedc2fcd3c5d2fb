"""Markers smoothed as points, for the coordinate sets whose coordinates are points.

Seed 004 (§4, §6.1) computed its two formulations in two codes: the joint-coordinate code
took the angles from the markers and smoothed them in q; the natural-coordinate code
smoothed the marker positions themselves in x. :func:`smooth_markers` does the second
(the same splines, :mod:`symbio.motion.smoothing`, applied to each marker's x and y), and
:class:`MeasuredTrajectory` hands those smoothed positions, velocities and accelerations to
a formulation in place of the exact motion of the body points they sit on — so that the
natural formulation sees what the paper's natural code saw, smoothed markers that no
longer keep the segments' lengths exactly, while the angles (and every other coordinate
set) come from the smoothed angles.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from symbio.model import Model
from symbio.motion.data import MarkerData
from symbio.motion.errors import MotionError
from symbio.motion.smoothing import Smoothing, smooth
from symbio.motion.trajectory import Trajectory

__all__ = ["MeasuredTrajectory", "SmoothedMarkers", "smooth_markers"]

#: a body point and a marker are the same point when their exact motions differ by less
COINCIDENT = 1e-9  # m


@dataclass(frozen=True)
class SmoothedMarkers:
    """Smoothed marker positions, velocities and accelerations, (K, 2) each, at ``t``."""

    t: np.ndarray
    position: dict[str, np.ndarray]
    velocity: dict[str, np.ndarray]
    acceleration: dict[str, np.ndarray]
    notes: str = ""


def smooth_markers(data: MarkerData, smoothing: Smoothing | None = None) -> SmoothedMarkers:
    """Smooth and differentiate every marker's x and y with ``smoothing`` (default: the
    seed's cubic splines refit on 4K points), as a natural-coordinate code would."""
    s = smoothing or Smoothing()
    names = list(data.markers)
    if not names:
        raise MotionError("no markers to smooth", file=data.source)
    stacked = np.concatenate([data.markers[n] for n in names], axis=1)
    t, x, xd, xdd = smooth(data.t, stacked, s, source=data.source)
    cut = {n: slice(2 * i, 2 * i + 2) for i, n in enumerate(names)}
    return SmoothedMarkers(
        t,
        {n: x[:, c] for n, c in cut.items()},
        {n: xd[:, c] for n, c in cut.items()},
        {n: xdd[:, c] for n, c in cut.items()},
        notes=f"markers smoothed in x: {s.describe()}",
    )


@dataclass
class MeasuredTrajectory(Trajectory):
    """A :class:`Trajectory` whose body points that carry a marker move as the smoothed
    markers do (:meth:`points`); the angles, the support and every other point keep the
    trajectory's motion. Asking for a point that carries no marker is an error: the
    measured coordinates are the markers."""

    measured: SmoothedMarkers | None = None

    @classmethod
    def of(cls, trajectory: Trajectory, measured: SmoothedMarkers) -> MeasuredTrajectory:
        """``trajectory`` with the smoothed markers ``measured`` (at the same times)."""
        if measured.t.shape != trajectory.t.shape or np.max(
            np.abs(measured.t - trajectory.t), initial=0.0
        ) > 1e-9:
            raise MotionError(
                "the smoothed markers and the trajectory must have the same times",
                file=trajectory.source,
            )
        names = [m.name for m in trajectory.model.markers]
        missing = [n for n in names if n not in measured.position]
        if missing:
            raise MotionError(f"no smoothed data for marker(s) {', '.join(missing)}",
                              file=trajectory.source)
        base = {f.name: getattr(trajectory, f.name) for f in fields(Trajectory) if f.init}
        base["_cache"] = {}
        notes = "; ".join(p for p in (trajectory.notes, measured.notes) if p)
        return cls(**{**base, "notes": notes}, measured=measured)

    def frames(self, start: int, stop: int) -> MeasuredTrajectory:
        """Frames ``start:stop``, with the smoothed markers of those frames."""
        cut = slice(start, stop)
        m = self.measured
        part = SmoothedMarkers(
            m.t[cut],
            {n: v[cut] for n, v in m.position.items()},
            {n: v[cut] for n, v in m.velocity.items()},
            {n: v[cut] for n, v in m.acceleration.items()},
            notes=m.notes,
        )
        base = super().frames(start, stop)  # the notes already name the markers' smoothing
        return MeasuredTrajectory(
            **{f.name: getattr(base, f.name) for f in fields(Trajectory) if f.init},
            measured=part,
        )

    def for_model(self, model: Model) -> MeasuredTrajectory:
        base = super().for_model(model)
        return self if base is self else MeasuredTrajectory.of(base, self.measured)

    def points(
        self, points: Sequence[tuple[str, tuple[float, float]]]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """As :meth:`Trajectory.points`, each point taken from the smoothed marker that sits
        on it (the same point on every frame of the exact motion)."""
        exact = super().points(points)
        markers = list(self.model.markers)
        at_markers = super().points([(m.body, m.at) for m in markers])[0]
        out = [a.copy() for a in exact]
        for i, (body, at) in enumerate(points):
            here = exact[0][:, 2 * i : 2 * i + 2]
            match = [
                m.name
                for k, m in enumerate(markers)
                if np.max(np.abs(at_markers[:, 2 * k : 2 * k + 2] - here)) < COINCIDENT
            ]
            if not match:
                raise MotionError(
                    f"point {tuple(at)} of {body} carries no marker: the measured "
                    "coordinates are the markers",
                    file=self.source,
                )
            name = match[0]
            for arr, data in zip(
                out,
                (self.measured.position, self.measured.velocity, self.measured.acceleration),
                strict=True,
            ):
                arr[:, 2 * i : 2 * i + 2] = data[name]
        return tuple(out)

    def marker_points(self, points: Sequence[tuple[str, tuple[float, float]]]) -> bool:
        """True if every one of ``points`` carries a marker (so :meth:`points` serves it)."""
        try:
            self.points(points)
        except MotionError:
            return False
        return True
