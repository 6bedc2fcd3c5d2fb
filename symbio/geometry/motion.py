"""Positions, velocities and accelerations of body points over K frames, from the absolute
angles φ, φ̇, φ̈ and the support motion r_S, ṙ_S, r̈_S (NumPy, vectorized over frames).

With d = R(φ) a the offset of a local point a (:meth:`Algebra.rotate`, seed 004 eq. 3),
the time derivatives are exact:

    ḋ = φ̇ R d,   d̈ = φ̈ R d − φ̇² d     (R: rotation by +90°)

so r_P = r_S + Σ R(φ_k) a_k along the chain gives ṙ_P and r̈_P analytically. The support
translates with r_S(t) but never rotates; its points are global offsets from its origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.geometry.algebra import NUMERIC
from symbio.model import Model

__all__ = ["BodyMotion", "body_motions", "point_motion", "rotate"]

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class BodyMotion:
    """Motion of one body over K frames: origin (proximal joint; the support's origin)
    position, velocity, acceleration (K, 2), and absolute angle φ, φ̇, φ̈ (K,)."""

    origin: np.ndarray
    origin_d: np.ndarray
    origin_dd: np.ndarray
    phi: np.ndarray
    phi_d: np.ndarray
    phi_dd: np.ndarray
    rotates: bool = True


def rotate(phi: np.ndarray, at: Vec2) -> np.ndarray:
    """R(φ) a for each frame, (K, 2)."""
    return np.stack(NUMERIC.rotate(np.asarray(phi, float), at), axis=-1)


def _perp(d: np.ndarray) -> np.ndarray:
    return np.stack(NUMERIC.perp((d[..., 0], d[..., 1])), axis=-1)


def point_motion(body: BodyMotion, at: Vec2) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration (each (K, 2)) of the point ``at`` of ``body``."""
    if not body.rotates:  # support: a global offset, translating with the origin
        return body.origin + np.asarray(at, float), body.origin_d.copy(), body.origin_dd.copy()
    d = rotate(body.phi, at)
    dp = _perp(d)
    pos = body.origin + d
    vel = body.origin_d + body.phi_d[:, None] * dp
    acc = body.origin_dd + body.phi_dd[:, None] * dp - (body.phi_d**2)[:, None] * d
    return pos, vel, acc


def body_motions(
    model: Model,
    phi: np.ndarray,
    phi_d: np.ndarray,
    phi_dd: np.ndarray,
    r_S: np.ndarray,
    r_S_d: np.ndarray,
    r_S_dd: np.ndarray,
) -> dict[str, BodyMotion]:
    """:class:`BodyMotion` of the support and of every segment (columns of φ in model
    segment order)."""
    K = phi.shape[0]
    zero = np.zeros(K)
    bodies = {
        model.support.name: BodyMotion(
            np.asarray(r_S, float),
            np.asarray(r_S_d, float),
            np.asarray(r_S_dd, float),
            zero,
            zero,
            zero,
            rotates=False,
        )
    }
    for i, seg in enumerate(model.segments):  # topological order: parents first
        j = model.parent_joint(seg.name)
        if j.location is None:
            pos, vel, acc = point_motion(bodies[j.parent], j.at)
        else:
            pos, vel, acc = _moving_centre(bodies[j.parent], j.location, phi[:, i],
                                           phi_d[:, i], phi_dd[:, i])
        bodies[seg.name] = BodyMotion(pos, vel, acc, phi[:, i], phi_d[:, i], phi_dd[:, i])
    return bodies


def _moving_centre(parent: BodyMotion, location, phi, phi_d, phi_dd):
    """Position, velocity, acceleration of a moving joint centre a(θ) on ``parent``
    (θ = φ − φ_parent): r = O + R a, ṙ = Ȯ + φ̇_p R⊥a + R a′θ̇,
    r̈ = Ö + φ̈_p R⊥a − φ̇_p² R a + 2 φ̇_p R⊥a′ θ̇ + R (a″θ̇² + a′θ̈)."""
    if parent.rotates:
        th = phi - parent.phi
        th_d, th_dd = phi_d - parent.phi_d, phi_dd - parent.phi_dd
        rot = parent.phi
    else:
        th, th_d, th_dd = phi, phi_d, phi_dd
        rot = np.zeros_like(phi)
    a = np.stack([np.broadcast_to(f.value(th), th.shape) for f in (location.xi, location.eta)],
                 -1)
    a1 = np.stack([np.broadcast_to(f.slope(th), th.shape) for f in (location.xi, location.eta)],
                  -1)
    a2 = np.stack([np.broadcast_to(f.curvature(th), th.shape)
                   for f in (location.xi, location.eta)], -1)

    def R(v):
        if not parent.rotates:
            return v
        return np.stack(NUMERIC.rotate(rot, (v[:, 0], v[:, 1])), axis=-1)

    d, d1 = R(a), R(a1)
    w, al = parent.phi_d, parent.phi_dd
    pos = parent.origin + d
    vel = parent.origin_d + w[:, None] * _perp(d) + th_d[:, None] * d1
    acc = (parent.origin_dd + al[:, None] * _perp(d) - (w**2)[:, None] * d
           + 2 * (w * th_d)[:, None] * _perp(d1)
           + R(a2 * (th_d**2)[:, None] + a1 * th_dd[:, None]))
    return pos, vel, acc
