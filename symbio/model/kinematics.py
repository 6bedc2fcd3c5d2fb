"""Numeric planar kinematics of a model, with NumPy only (no SymPy).

Used for summaries (``symbio check``) and as an independent check of the symbolic
derivation: positions from joint angles (seed 004, eq. 3), muscle lengths and moment
arms of ``points`` paths from the geometry of their straight pieces.
"""

from __future__ import annotations

import math

import numpy as np

from symbio.model.types import EffectivePath, Model, Muscle, Point, PointsPath


def absolute_angles(model: Model, theta: dict[str, float]) -> dict[str, float]:
    """Absolute angles φ of every body from relative joint angles θ (φ_support = 0)."""
    phi = {model.support.name: 0.0}
    for seg in model.segments:  # topological order: the parent is already known
        j = model.parent_joint(seg.name)
        phi[seg.name] = phi[j.parent] + theta.get(j.name, 0.0)
    return phi


def local_to_global(phi: float, origin: np.ndarray, at: tuple[float, float]) -> np.ndarray:
    """Seed 004 eq. (3): x = x_P + ξ sin φ + η cos φ, y = y_P − ξ cos φ + η sin φ."""
    xi, eta = at
    s, c = math.sin(phi), math.cos(phi)
    return origin + np.array([xi * s + eta * c, -xi * c + eta * s])


def frames(model: Model, theta: dict[str, float], support_position=None):
    """(origin, φ) of every body: the proximal-joint position and absolute angle."""
    phi = absolute_angles(model, theta)
    base = np.asarray(
        model.support.position if support_position is None else support_position, float
    )
    origin = {model.support.name: base}
    for seg in model.segments:
        j = model.parent_joint(seg.name)
        if j.parent == model.support.name:
            origin[seg.name] = base + np.asarray(j.at, float)
        else:
            origin[seg.name] = local_to_global(phi[j.parent], origin[j.parent], j.at)
    return origin, phi


def point_position(model: Model, theta: dict[str, float], point: Point) -> np.ndarray:
    """Global position of a body-fixed point."""
    origin, phi = frames(model, theta)
    if point.body == model.support.name:
        return origin[point.body] + np.asarray(point.at, float)
    return local_to_global(phi[point.body], origin[point.body], point.at)


def joint_position(model: Model, theta: dict[str, float], joint: str) -> np.ndarray:
    """Global position of a joint centre."""
    origin, _ = frames(model, theta)
    return origin[model.joint(joint).child]


def path_length(model: Model, theta: dict[str, float], path: PointsPath) -> float:
    """Length of a points path: the sum of its straight pieces."""
    pts = [point_position(model, theta, p) for p in path.points]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(pts[:-1], pts[1:], strict=True)))


def moment_arm(model: Model, theta: dict[str, float], muscle: Muscle, joint: str) -> float:
    """Signed moment arm −∂l/∂θ_joint [m] (positive for flexion) at posture ``theta``.

    For a points path, computed exactly from the geometry: a point distal to the joint
    moves with velocity ẑ × (P − J) per unit θ̇, so ∂l/∂θ = Σ uᵢ·(∂Bᵢ − ∂Aᵢ) over the
    straight pieces Aᵢ→Bᵢ with unit vectors uᵢ. For an effective path, the signed
    polynomial or constant of that crossing.
    """
    if isinstance(muscle.path, EffectivePath):
        return muscle.path.crossing(joint).signed_moment_arm(theta.get(joint, 0.0))
    child = model.joint(joint).child
    centre = joint_position(model, theta, joint)

    def moves(body: str) -> bool:
        return child in model.ancestors(body)

    def dpoint(p: Point, pos: np.ndarray) -> np.ndarray:
        if not moves(p.body):
            return np.zeros(2)
        r = pos - centre
        return np.array([-r[1], r[0]])

    pts = muscle.path.points
    pos = [point_position(model, theta, p) for p in pts]
    dl = 0.0
    for i in range(len(pts) - 1):
        a, b = pos[i], pos[i + 1]
        u = (b - a) / np.linalg.norm(b - a)
        dl += float(u @ (dpoint(pts[i + 1], b) - dpoint(pts[i], a)))
    return -dl
