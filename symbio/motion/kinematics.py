"""Vectorized planar kinematics over K frames: positions, velocities and accelerations of
body-fixed points from absolute angles φ, φ̇, φ̈ and the support motion r_S, ṙ_S, r̈_S.

Conventions (seed 004 eq. 3; ../shared/DESIGN.md): a local point a = (ξ, η) of segment i
sits at r_P + R(φᵢ) a with R(φ) a = (ξ sin φ + η cos φ, −ξ cos φ + η sin φ). With
d = R(φ) a, its time derivatives are exact:

    ḋ = φ̇ d⊥,   d̈ = φ̈ d⊥ − φ̇² d,   d⊥ = (−d_y, d_x),

so r_P = r_S + Σ R(φ_k) a_k along the chain gives ṙ_P and r̈_P analytically. The support
translates with r_S(t) but never rotates; its points are global offsets from its origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.model import Model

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
    """R(φ) a for each frame: (K, 2) = (ξ sin φ + η cos φ, −ξ cos φ + η sin φ)."""
    xi, eta = at
    s, c = np.sin(phi), np.cos(phi)
    return np.stack([xi * s + eta * c, -xi * c + eta * s], axis=-1)


def _perp(d: np.ndarray) -> np.ndarray:
    return np.stack([-d[..., 1], d[..., 0]], axis=-1)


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
        pos, vel, acc = point_motion(bodies[j.parent], j.at)
        bodies[seg.name] = BodyMotion(pos, vel, acc, phi[:, i], phi_d[:, i], phi_dd[:, i])
    return bodies


def relative_from_absolute(model: Model, phi: np.ndarray) -> np.ndarray:
    """θ (K, n), one column per segment's parent joint: θ_J = φ_child − φ_parent."""
    index = {s.name: i for i, s in enumerate(model.segments)}
    theta = np.empty_like(phi)
    for i, seg in enumerate(model.segments):
        parent = model.parent_joint(seg.name).parent
        theta[:, i] = phi[:, i] - (phi[:, index[parent]] if parent in index else 0.0)
    return theta


def absolute_from_relative(model: Model, theta: np.ndarray) -> np.ndarray:
    """φ (K, n) from θ (K, n) (columns in segment order, each its parent joint's θ)."""
    index = {s.name: i for i, s in enumerate(model.segments)}
    phi = np.empty_like(theta)
    for i, seg in enumerate(model.segments):
        parent = model.parent_joint(seg.name).parent
        phi[:, i] = theta[:, i] + (phi[:, index[parent]] if parent in index else 0.0)
    return phi


def natural_points(model: Model) -> list[tuple[str, str, Vec2]]:
    """The basic points of the natural coordinates as (name, body, local point), in the
    order of :func:`symbio.mechanics.coordinates.natural_layout`: per segment, its proximal
    joint (named after the joint) unless that joint sits at the parent segment's distal end
    (then it is the parent's end point), then its distal end ``<segment>_end`` (ξ = l, η = 0).
    """
    points: list[tuple[str, str, Vec2]] = []
    for seg in model.segments:
        j = model.parent_joint(seg.name)
        shared = j.parent != model.support.name and j.at == (
            model.segment(j.parent).length,
            0.0,
        )
        if not shared:
            points.append((j.name, seg.name, (0.0, 0.0)))
        points.append((f"{seg.name}_end", seg.name, (seg.length, 0.0)))
    return points
