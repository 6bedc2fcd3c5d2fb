"""Inverse dynamics of the joint coordinates in recursive (Newton–Euler) form.

M̄q̈ + d̄ − f̄_g expanded from DᵀMD costs O(n²) operations per frame; the same quantity by
a forward pass of accelerations and a backward pass of joint forces costs O(n) — the
structure RNEA exploits (DESIGN.md: "prefer structure over expansion"). The result is a
list of assignments to intermediate symbols followed by the output, which the emitters
turn into straight-line code; tests check it equals the projected form exactly.

For segment i with proximal joint P, centre-of-mass offset d_C = r_C − r_P and absolute
angle φ (angular velocity ω = φ̇, acceleration α = φ̈)::

    a_point = a_P + α R d − ω² d                      (d = point − P; R: +90° rotation)
    F_i     = m (a_C − g) − F_loads + Σ_children F_c      force on i from its parent
    τ_i     = J_C α + d_C × m (a_C − g) − M_loads + Σ_children (d_c × F_c + τ_c)

τ_i is the generalized force on the relative angle θ_i; on absolute angles,
τ_φ = Tᵀ τ_θ, i.e. τ_φ,i = τ_θ,i − Σ_children τ_θ,c.
"""

from __future__ import annotations

import sympy as sp

from symbio.mechanics.coordinates import lumped_inertia
from symbio.mechanics.equations import Equations
from symbio.mechanics.frames import R90, cross2
from symbio.model.names import identifier


def recursive_inverse_dynamics(eq: Equations) -> tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Matrix]:
    """Assignments and output τ = M̄q̈ + d̄ − f̄_g (no muscles) of a joint-coordinate set."""
    if eq.coords not in ("joint", "relative"):
        raise ValueError("the recursive form is for joint coordinates")
    model, symbols, frames = eq.model, eq.symbols, eq.frames
    steps: list[tuple[sp.Symbol, sp.Expr]] = []

    def let(name: str, expr: sp.Expr) -> sp.Expr:
        if expr.is_Atom:
            return expr
        s = sp.Symbol(f"rne_{identifier(name)}", real=True)
        steps.append((s, expr))
        return s

    def let2(name: str, v: sp.Matrix) -> sp.Matrix:
        return sp.Matrix([let(f"{name}_x", v[0]), let(f"{name}_y", v[1])])

    sup = model.support.name
    omega: dict[str, sp.Expr] = {sup: sp.Integer(0)}
    alpha: dict[str, sp.Expr] = {sup: sp.Integer(0)}
    a_origin: dict[str, sp.Matrix] = {sup: eq.support.rdd}
    a_com: dict[str, sp.Matrix] = {}
    d_com: dict[str, sp.Matrix] = {}
    d_joint: dict[str, sp.Matrix] = {}  # child joint offset on its parent, per child
    g = sp.Matrix([0, -symbols.g])

    for i, seg in enumerate(model.segments):
        j = model.parent_joint(seg.name)
        if eq.coords == "joint":
            omega[seg.name], alpha[seg.name] = eq.qd[i], eq.qdd[i]
        else:
            omega[seg.name] = let(f"w_{seg.name}", omega[j.parent] + eq.qd[i])
            alpha[seg.name] = let(f"al_{seg.name}", alpha[j.parent] + eq.qdd[i])
        parent = frames[j.parent]
        d = parent.point(*symbols.joint_at[j.name]) - parent.origin
        d_joint[seg.name] = d = let2(f"dj_{seg.name}", d)
        if j.parent == sup:
            a_p = a_origin[sup]
        else:
            w, al = omega[j.parent], alpha[j.parent]
            a_p = a_origin[j.parent] + al * (R90 * d) - w**2 * d
        a_origin[seg.name] = let2(f"aP_{seg.name}", a_p)
        m, xi, eta, _ = lumped_inertia(symbols, seg.name)
        dc = frames[seg.name].point(xi, eta) - frames[seg.name].origin
        d_com[seg.name] = dc = let2(f"dC_{seg.name}", dc)
        w, al = omega[seg.name], alpha[seg.name]
        a_com[seg.name] = let2(f"aC_{seg.name}", a_origin[seg.name] + al * (R90 * dc) - w**2 * dc)

    force: dict[str, sp.Matrix] = {}
    torque: dict[str, sp.Expr] = {}
    for seg in reversed(model.segments):
        m, _, _, J = lumped_inertia(symbols, seg.name)
        fr = frames[seg.name]
        inertial = m * (a_com[seg.name] - g)
        F = inertial
        tau = J * alpha[seg.name] + cross2(d_com[seg.name], inertial)
        for body, lxi, leta, fx, fy in symbols.loads:
            if body == seg.name:
                f = sp.Matrix([fx, fy])
                F = F - f
                tau = tau - cross2(fr.point(lxi, leta) - fr.origin, f)
        for child in model.segments:
            if model.parent_joint(child.name).parent == seg.name:
                F = F + force[child.name]
                tau = tau + cross2(d_joint[child.name], force[child.name]) + torque[child.name]
        force[seg.name] = let2(f"F_{seg.name}", F)
        torque[seg.name] = let(f"tau_{seg.name}", tau)

    out = []
    for seg in model.segments:
        t = torque[seg.name]
        if eq.coords == "joint":
            for child in model.segments:
                if model.parent_joint(child.name).parent == seg.name:
                    t = t - torque[child.name]
        out.append(t)
    return steps, sp.Matrix(out)
