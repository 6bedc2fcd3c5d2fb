"""Muscle path geometry: the force vectors a muscle puts on each body, its length,
shortening velocity and moment arms — in any coordinate set, from the body frames.

A muscle is a massless cable under tension F (../shared/DESIGN.md, "Muscles"). Its path is
a chain of *nodes*, each a circle with centre c and signed radius ρ, fixed on one body:

- ``points`` path (seed 004, Fig. 2): the origin, via points and insertion, all ρ = 0;
- ``effective`` path (Figs. 3–5): the effective origin (ρ = 0), then one circle per
  crossed joint, centred on the joint, with radius r(α) — the prescribed moment arm — on
  the side of the muscle's action. The circle of joint k is fixed on the body on the
  insertion side of k; the line leaving the last circle acts on the insertion body.

Consecutive nodes a → b are joined by their common tangent. With Δ = c_b − c_a,
L = |Δ|, m̂ = R Δ̂ and δ = ρ_b − ρ_a, the direction is w = √(1 − δ²/L²) Δ̂ − (δ/L) m̂ and
the tangent points are T = c − ρ n with n = R w::

        c_a ●───ρ_a──T_a ─────── w ──────▶ T_b──ρ_b── ● c_b

Node a receives +F w at T_a, node b receives −F w at T_b (the cable pulls both ends
together), so the forces on all bodies sum to zero force and zero moment (invariant 2).
The sign of ρ makes the moment about each crossed joint of the forces on its distal side
equal to s r F, s = +1 for a flexor, −1 for an extensor (invariant 1): ρ = −s r when the
path crosses the joint outwards (parent → child), ρ = +s r inwards.

Length: for a ``points`` path the sum of its pieces; for an ``effective`` path the length
that makes virtual work match, l = l₀ − Σₖ sₖ ∫₀^θₖ rₖ dθ (DESIGN.md), so that the moment
arm −∂l/∂θₖ is sₖ rₖ and v = −dl/dt = Σₖ sₖ rₖ θ̇ₖ (invariants 3 and 4; seed 004 eq. 24).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symbio.mechanics.frames import R90, Frames
from symbio.mechanics.parameters import ModelSymbols
from symbio.model import EffectivePath, Model, Muscle, PointsPath


@dataclass
class AppliedForce:
    """Force ``force`` (per unit tension, a 2-vector) at global point ``at`` of ``body``."""

    body: str
    at: sp.Matrix
    force: sp.Matrix


@dataclass
class MuscleGeometry:
    """A muscle in one coordinate set: its forces per unit tension on every body (the
    support included), its length ``length`` and its signed moment arms about the joints
    it crosses, as expressions of the coordinates and parameters."""

    name: str
    forces: list[AppliedForce]
    length: sp.Expr
    moment_arms: dict[str, sp.Expr]


@dataclass
class _Node:
    body: str
    centre: sp.Matrix
    rho: sp.Expr


def _insertion_side(model: Model, joint: str, outward: bool) -> str:
    j = model.joint(joint)
    return j.child if outward else j.parent


def moment_arm_magnitude(coeffs: list[sp.Symbol], variable: str, theta: sp.Expr) -> sp.Expr:
    """r(θ): a constant (one coefficient) or the polynomial of seed 004 eq. (1) in the
    included angle α = π − θ or in θ, coefficients highest power first (Horner)."""
    v = sp.pi - theta if variable == "included_angle" else theta
    r: sp.Expr = sp.Integer(0)
    for c in coeffs:
        r = r * v + c
    return r


def _arm_integral(coeffs: list[sp.Symbol], variable: str, theta: sp.Expr) -> sp.Expr:
    """∫₀^θ r(θ') dθ' in closed form."""
    t = sp.Dummy("t", real=True)
    prim = sp.integrate(sp.expand(moment_arm_magnitude(coeffs, variable, t)), (t, 0, t))
    return prim.subs(t, theta)


def _arm_spec(muscle: Muscle, joint: str) -> tuple[int, str]:
    c = muscle.path.crossing(joint)
    sign = 1 if c.action == "flexor" else -1
    variable = getattr(c.moment_arm, "variable", "relative_angle")
    return sign, variable


def muscle_geometry(
    model: Model, symbols: ModelSymbols, frames: Frames, muscle: Muscle
) -> MuscleGeometry:
    """Forces, length and moment arms of ``muscle`` in the coordinate set of ``frames``."""
    ms = symbols.muscles[muscle.name]
    nodes: list[_Node] = []
    arms: dict[str, sp.Expr] = {}
    joint_centre = {j.name: frames.point(j.parent, *symbols.joint_at[j.name]) for j in model.joints}
    if isinstance(muscle.path, PointsPath):
        for body, xi, eta in ms.points:
            nodes.append(_Node(body, frames.point(body, xi, eta), sp.Integer(0)))
    else:
        assert isinstance(muscle.path, EffectivePath)
        body, xi, eta = ms.points[0]
        nodes.append(_Node(body, frames.point(body, xi, eta), sp.Integer(0)))
        walk = model.walk(muscle.path.origin_body, muscle.path.insertion_body)
        length = ms.l0
        for joint, outward in walk:
            sign, variable = _arm_spec(muscle, joint)
            j = model.joint(joint)
            theta = frames.relative_angle(j.parent, j.child)
            r = moment_arm_magnitude(ms.arms[joint], variable, theta)
            rho = -sign * r if outward else sign * r
            nodes.append(_Node(_insertion_side(model, joint, outward), joint_centre[joint], rho))
            arms[joint] = sign * r
            length = length - sign * _arm_integral(ms.arms[joint], variable, theta)

    forces: list[AppliedForce] = []
    pieces: list[sp.Expr] = []
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        delta = b.centre - a.centre
        L = sp.sqrt(delta.dot(delta))
        d_hat = delta / L
        m_hat = R90 * d_hat
        if a.rho == 0 and b.rho == 0:
            w = d_hat
            n = m_hat
        else:
            s = -(b.rho - a.rho) / L
            w = sp.sqrt(1 - s**2) * d_hat + s * m_hat
            n = R90 * w
        forces.append(AppliedForce(a.body, a.centre - a.rho * n, w))
        forces.append(AppliedForce(b.body, b.centre - b.rho * n, -w))
        pieces.append(L)

    if isinstance(muscle.path, PointsPath):
        length = sum(pieces, sp.Integer(0))
        for joint in model.crossed_joints(muscle):
            j = model.joint(joint)
            # −∂l/∂θ_J: rotate the distal side of J by ε and differentiate at ε = 0
            arms[joint] = _points_moment_arm(model, symbols, frames, muscle, joint)
    return MuscleGeometry(muscle.name, forces, length, arms)


def _points_moment_arm(
    model: Model, symbols: ModelSymbols, frames: Frames, muscle: Muscle, joint: str
) -> sp.Expr:
    """−∂l/∂θ_J of a points path: each point distal to J moves with ẑ × (P − c_J)."""
    ms = symbols.muscles[muscle.name]
    j = model.joint(joint)
    centre = frames.point(j.parent, *symbols.joint_at[joint])
    pts = [(body, frames.point(body, xi, eta)) for body, xi, eta in ms.points]

    def velocity(body: str, p: sp.Matrix) -> sp.Matrix:
        if j.child in model.ancestors(body):
            return R90 * (p - centre)
        return sp.zeros(2, 1)

    dl = sp.Integer(0)
    for (ba, a), (bb, b) in zip(pts[:-1], pts[1:], strict=True):
        d = b - a
        u = d / sp.sqrt(d.dot(d))
        dl += u.dot(velocity(bb, b) - velocity(ba, a))
    return -dl


def all_muscles(model: Model, symbols: ModelSymbols, frames: Frames) -> list[MuscleGeometry]:
    """Geometry of every muscle of ``model``, in model order."""
    return [muscle_geometry(model, symbols, frames, m) for m in model.muscles]
