"""Absolute angles from planar marker trajectories (seed 004 §4: markers at S, E, W).

For each segment, the markers whose local coordinates on it are known are

- the model's markers on the segment itself (their ``at``),
- markers at the segment's proximal joint that the model places on the parent (a marker on
  the parent at the joint's ``at``) — they sit at (0, 0) of the segment,
- markers at (0, 0) of a child segment, i.e. at the child's joint, which sits at that
  joint's ``at`` on the segment.

A joint whose centre moves with its angle (``[joints.NAME.location]``, the gait models'
knee) has no fixed place on its parent: markers at it are not used for either segment
(markers on the segments themselves are).

With two or more such markers, φ of the segment is the least-squares rotation (2D
Procrustes/Kabsch) taking the local points onto the measured ones; it is exact for
noiseless data. The support origin r_S comes from the marker at the base joint
(r_S = marker − joint.at), or from the fitted origin of the base segment when there is
none (or ``support_from="fit"``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from symbio.geometry.algebra import NUMERIC
from symbio.model import Model
from symbio.motion.data import AngleData, MarkerData
from symbio.motion.errors import MotionError

Vec2 = tuple[float, float]
_TOL = 1e-12


def _same(a: Vec2, b: Vec2) -> bool:
    return abs(a[0] - b[0]) <= _TOL and abs(a[1] - b[1]) <= _TOL


def segment_markers(model: Model, segment: str) -> list[tuple[str, Vec2]]:
    """(marker name, local point on ``segment``) of every model marker whose position on
    ``segment`` is known (see the module docstring)."""
    seg_joint = model.parent_joint(segment)
    found: list[tuple[str, Vec2]] = []
    for m in model.markers:
        if m.body == segment:
            found.append((m.name, tuple(m.at)))
        elif (m.body == seg_joint.parent and seg_joint.location is None
              and _same(m.at, seg_joint.at)):
            found.append((m.name, (0.0, 0.0)))
        else:
            for j in model.joints:
                if (j.parent == segment and j.location is None and m.body == j.child
                        and _same(m.at, (0.0, 0.0))):
                    found.append((m.name, tuple(j.at)))
    return found


def fit_rotation(local: np.ndarray, measured: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares planar rigid fit: φ (K,) and origin o (K, 2) minimising
    Σᵢ |o + R(φ) aᵢ − pᵢ|² for local points ``local`` (m, 2) and ``measured`` (K, m, 2),
    with R(φ) a = (ξ sin φ + η cos φ, −ξ cos φ + η sin φ) — a rotation by β = φ − π/2."""
    a = local - local.mean(axis=0)
    p_mean = measured.mean(axis=1)
    p = measured - p_mean[:, None, :]
    cross = np.sum(a[None, :, 0] * p[..., 1] - a[None, :, 1] * p[..., 0], axis=1)
    dot = np.sum(a[None, :, 0] * p[..., 0] + a[None, :, 1] * p[..., 1], axis=1)
    beta = np.arctan2(cross, dot)
    phi = beta + np.pi / 2
    am = local.mean(axis=0)
    origin = p_mean - np.stack(NUMERIC.rotate(phi, am), axis=1)
    return phi, origin


def _wrap_unwrap(phi: np.ndarray) -> np.ndarray:
    """Continuous in time, first frame in (−π, π]."""
    phi = np.unwrap(phi)
    shift = np.round(phi[0] / (2 * np.pi)) * 2 * np.pi
    return phi - shift


def angles_from_markers(
    model: Model,
    data: MarkerData,
    *,
    support_from: Literal["marker", "fit"] = "marker",
    max_residual: float = 0.05,
) -> AngleData:
    """Absolute angles φ of every segment (and the support origin r_S when the support's
    motion is prescribed) from marker trajectories.

    Raises :class:`MotionError` naming the file (``data.source``) and the marker columns
    when a segment has fewer than two usable markers (missing columns, or a model without
    enough markers), when a segment's markers coincide, or when the markers do not fit the
    segment's geometry (RMS residual above ``max_residual`` [m] — wrong units or a
    mislabelled marker).
    """
    if support_from not in ("marker", "fit"):
        raise MotionError(f"support_from must be 'marker' or 'fit', got {support_from!r}")
    src = data.source
    phi: dict[str, np.ndarray] = {}
    origins: dict[str, np.ndarray] = {}
    residuals: dict[str, np.ndarray] = {}
    for seg in model.segments:
        known = segment_markers(model, seg.name)
        usable = [(n, at) for n, at in known if n in data.markers]
        missing = [n for n, _ in known if n not in data.markers]
        if len(usable) < 2:
            if missing:
                cols = ", ".join(f"{n}_x/{n}_y" for n in missing)
                msg = (
                    f"segment '{seg.name}' needs two markers whose positions on it are known; "
                    f"the model's markers {', '.join(n for n, _ in known)} qualify but the "
                    f"data have no column {cols} (markers in the data: "
                    f"{', '.join(data.markers) or 'none'})"
                )
                raise MotionError(msg, file=src, column=f"{missing[0]}_x")
            moving = [j.name for j in model.joints if j.location is not None
                      and seg.name in (j.parent, j.child)]
            why = (f" (markers at joint {', '.join(moving)} do not count: its centre moves "
                   "with its angle)" if moving else "")
            raise MotionError(
                f"segment '{seg.name}' needs two markers whose positions on it are known "
                f"(on it, or at one of its joints); model '{model.name}' has "
                f"{len(known)}: {', '.join(n for n, _ in known) or 'none'}{why}",
                file=src,
            )
        local = np.array([at for _, at in usable], float)
        if np.max(np.linalg.norm(local - local[0], axis=1)) < 1e-9:
            raise MotionError(
                f"segment '{seg.name}': markers {', '.join(n for n, _ in usable)} sit at the "
                "same point of the segment, which does not fix its angle",
                file=src,
            )
        measured = np.stack([data.markers[n] for n, _ in usable], axis=1)  # (K, m, 2)
        angle, origin = fit_rotation(local, measured)
        fitted = origin[:, None, :] + np.stack(
            NUMERIC.rotate(angle[:, None], (local[None, :, 0], local[None, :, 1])), axis=-1
        )
        rms = np.sqrt(np.mean(np.sum((fitted - measured) ** 2, axis=-1), axis=1))
        worst = int(np.argmax(rms))
        if rms[worst] > max_residual:
            raise MotionError(
                f"markers {', '.join(n for n, _ in usable)} do not fit segment '{seg.name}' "
                f"(RMS residual {rms[worst]:.4g} m at t = {data.t[worst]:g} s, more than "
                f"{max_residual:g} m): check the units (units='mm'?) and the marker labels",
                file=src,
            )
        phi[seg.name] = _wrap_unwrap(angle)
        origins[seg.name] = origin
        residuals[seg.name] = rms
    support = None
    if model.support.motion == "prescribed":
        support = _support_origin(model, data, origins, support_from)
    ignored = [n for n in data.markers if n not in {m.name for m in model.markers}]
    notes = data.notes
    if ignored:
        notes = "; ".join(p for p in (notes, f"markers not in the model ignored: {ignored}") if p)
    return AngleData(
        t=data.t,
        angles=phi,
        kind="absolute",
        support=support,
        synthetic=data.synthetic,
        source=src,
        notes=notes,
        residuals=residuals,
    )


def _support_origin(
    model: Model, data: MarkerData, origins: dict[str, np.ndarray], support_from: str
) -> np.ndarray:
    """r_S from each base joint (marker there, or fitted origin), averaged."""
    sup = model.support.name
    estimates = []
    for j in model.joints:
        if j.parent != sup:
            continue
        at = np.asarray(j.at, float)
        marker = None
        if support_from == "marker" and j.location is None:  # a moving centre: the fit
            for m in model.markers:
                on_child = m.body == j.child and _same(m.at, (0.0, 0.0))
                on_support = m.body == sup and _same(m.at, j.at)
                if (on_child or on_support) and m.name in data.markers:
                    marker = m.name
                    break
        origin = data.markers[marker] if marker else origins[j.child]
        estimates.append(origin - at)
    return np.mean(estimates, axis=0)
