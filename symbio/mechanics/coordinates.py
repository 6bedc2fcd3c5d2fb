"""Coordinate sets: symbols for the coordinates of each set and the body frames they give.

- ``joint``: absolute angles q = φ (seed 004 §3.1, the paper's joint coordinates);
- ``relative``: relative joint angles q = θ, θ_J = φ_child − φ_parent;
- ``natural``: Cartesian coordinates of basic points (§3.2): each segment's proximal
  point P and distal end Q; a child whose joint sits at its parent's distal end shares the
  parent's Q as its P (as S, E, W for the upper limb);
- ``absolute``: p = (x_C, y_C, θ) of each segment's centre of mass (eq. 2).

The support S0 translates with r_S = (x_S, y_S): inputs of the equations when its motion is
prescribed (with ṙ_S, r̈_S), parameters when it is fixed.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symbio.mechanics.frames import R90, BodyFrame, Frames, axis, cross2
from symbio.mechanics.parameters import ModelSymbols
from symbio.model import Model

COORDINATE_SETS = ("joint", "relative", "natural", "absolute")


@dataclass
class SupportMotion:
    """Position, velocity and acceleration of the support origin (2-vectors), and the
    input symbols among them (empty for a fixed support)."""

    r: sp.Matrix
    rd: sp.Matrix
    rdd: sp.Matrix
    inputs: list[sp.Symbol]

    @staticmethod
    def of(symbols: ModelSymbols) -> SupportMotion:
        if symbols.support_position is not None:
            zero = sp.zeros(2, 1)
            return SupportMotion(sp.Matrix(symbols.support_position), zero, zero, [])
        names = ("xS", "yS")
        r = [sp.Symbol(n, real=True) for n in names]
        rd = [sp.Symbol(f"{n}_d", real=True) for n in names]
        rdd = [sp.Symbol(f"{n}_dd", real=True) for n in names]
        return SupportMotion(sp.Matrix(r), sp.Matrix(rd), sp.Matrix(rdd), r + rd + rdd)


def lumped_inertia(
    symbols: ModelSymbols, segment: str
) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """Mass, centre of mass (ξ, η) and inertia about it of a segment with its point
    masses lumped in (parallel-axis theorem). Without point masses, the segment's own."""
    s = symbols.segments[segment]
    extra = [(m, xi, eta) for body, m, xi, eta in symbols.point_masses if body == segment]
    if not extra:
        return s.m, s.xi_C, s.eta_C, s.J_C
    m = s.m + sum(e[0] for e in extra)
    xi = (s.m * s.xi_C + sum(e[0] * e[1] for e in extra)) / m
    eta = (s.m * s.eta_C + sum(e[0] * e[2] for e in extra)) / m
    J = s.J_C + s.m * ((s.xi_C - xi) ** 2 + (s.eta_C - eta) ** 2)
    J += sum(e[0] * ((e[1] - xi) ** 2 + (e[2] - eta) ** 2) for e in extra)
    return m, xi, eta, J


def _support_frame(support: SupportMotion) -> BodyFrame:
    return BodyFrame(support.r, sp.Matrix([0, -1]), sp.Integer(0), global_offsets=True)


def angle_frames(
    model: Model, symbols: ModelSymbols, q: list[sp.Symbol], kind: str, support: SupportMotion
) -> tuple[Frames, dict[str, sp.Expr]]:
    """Frames for joint coordinates: ``kind = "joint"`` (q = absolute angles φ, one per
    segment in model order) or ``"relative"`` (q = θ, one per segment's parent joint).
    Returns the frames and φ of every segment as an expression of q."""
    sup = model.support.name
    phi: dict[str, sp.Expr] = {sup: sp.Integer(0)}
    bodies = {sup: _support_frame(support)}
    for i, seg in enumerate(model.segments):
        j = model.parent_joint(seg.name)
        phi[seg.name] = q[i] if kind == "joint" else phi[j.parent] + q[i]
        origin = bodies[j.parent].point(*symbols.joint_at[j.name])
        bodies[seg.name] = BodyFrame(origin, axis(phi[seg.name]), phi[seg.name])
    return Frames(bodies, list(q), {sup}), phi


@dataclass
class NaturalLayout:
    """Which basic point is each segment's P and Q (indices into the point list), and the
    joints whose child P is a separate point tied to its parent by a linear constraint."""

    P: dict[str, int]
    Q: dict[str, int]
    point_names: list[str]
    tied: list[str]  # joints with a separate child point (not at the parent's distal end)


def natural_layout(model: Model, symbols: ModelSymbols) -> NaturalLayout:
    P: dict[str, int] = {}
    Q: dict[str, int] = {}
    names: list[str] = []
    tied: list[str] = []
    for seg in model.segments:
        j = model.parent_joint(seg.name)
        if j.parent != model.support.name and symbols.joint_at_distal[j.name]:
            P[seg.name] = Q[j.parent]
        else:
            P[seg.name] = len(names)
            names.append(j.name)
            tied.append(j.name)
        Q[seg.name] = len(names)
        names.append(f"{seg.name}_end")
    return NaturalLayout(P, Q, names, tied)


def natural_frames(
    model: Model,
    symbols: ModelSymbols,
    x: list[sp.Symbol],
    layout: NaturalLayout,
    support: SupportMotion,
) -> Frames:
    """Frames from natural coordinates x = (x₁, y₁, x₂, y₂, …): origin P, u = (Q − P)/l."""
    sup = model.support.name
    bodies = {sup: _support_frame(support)}

    def pt(k: int) -> sp.Matrix:
        return sp.Matrix([x[2 * k], x[2 * k + 1]])

    for seg in model.segments:
        p, qv = pt(layout.P[seg.name]), pt(layout.Q[seg.name])
        u = (qv - p) / symbols.segments[seg.name].l
        bodies[seg.name] = BodyFrame(p, u, sp.atan2(u[0], -u[1]))
    frames = Frames(bodies, list(x), {sup})
    frames.relative_angle = _axes_relative_angle(frames)  # type: ignore[method-assign]
    return frames


def _axes_relative_angle(frames: Frames):
    def relative_angle(parent: str, child: str) -> sp.Expr:
        up, uc = frames[parent].u, frames[child].u
        return sp.atan2(cross2(up, uc), up.dot(uc))

    return relative_angle


def absolute_frames(
    model: Model, symbols: ModelSymbols, p: list[sp.Symbol], support: SupportMotion
) -> Frames:
    """Frames from absolute coordinates p = (x_C, y_C, θ) per segment (eq. 2)."""
    sup = model.support.name
    bodies = {sup: _support_frame(support)}
    for i, seg in enumerate(model.segments):
        _, xi, eta, _ = lumped_inertia(symbols, seg.name)
        xc, yc, th = p[3 * i], p[3 * i + 1], p[3 * i + 2]
        u = axis(th)
        origin = sp.Matrix([xc, yc]) - xi * u - eta * (R90 * u)
        bodies[seg.name] = BodyFrame(origin, u, th)
    return Frames(bodies, list(p), {sup})


def coordinate_symbols(model: Model, kind: str) -> tuple[list[sp.Symbol], list[str]]:
    """Coordinate symbols of a set and their human-readable names."""
    if kind == "joint":
        names = [f"phi_{s.name}" for s in model.segments]
    elif kind == "relative":
        names = [f"theta_{model.parent_joint(s.name).name}" for s in model.segments]
    elif kind == "absolute":
        names = [f"{c}_{s.name}" for s in model.segments for c in ("xC", "yC", "th")]
    else:
        raise ValueError(kind)
    return [sp.Symbol(n, real=True) for n in names], names


def natural_points(model: Model, symbols: ModelSymbols, layout: NaturalLayout, frames: Frames):
    """The natural coordinates x as expressions in another set's frames (e.g. joint
    angles): positions of the basic points P (proximal joints) and Q (distal ends)."""
    rows: list[sp.Expr] = []
    for k in range(len(layout.point_names)):
        seg = next(s.name for s in model.segments if k in (layout.Q[s.name], layout.P[s.name]))
        if layout.Q[seg] == k:
            pt = frames.point(seg, symbols.segments[seg].l, 0)
        else:
            pt = frames[seg].origin
        rows += [pt[0], pt[1]]
    return sp.Matrix(rows)


def absolute_coordinates(model: Model, symbols: ModelSymbols, frames: Frames) -> sp.Matrix:
    """p = (x_C, y_C, θ) of each segment as expressions in another set's frames."""
    rows: list[sp.Expr] = []
    for seg in model.segments:
        _, xi, eta, _ = lumped_inertia(symbols, seg.name)
        rc = frames.point(seg.name, xi, eta)
        rows += [rc[0], rc[1], frames[seg.name].angle]
    return sp.Matrix(rows)
