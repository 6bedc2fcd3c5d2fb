"""Natural coordinates (seed 004 §3.2): the Cartesian coordinates x = (x₁, y₁, x₂, y₂, …)
of basic points — each segment's proximal point P and distal end Q
(:func:`symbio.geometry.tree.natural_layout`) — with constant-length constraints and,
for a joint off its parent's distal end, two linear ties (eq. 14):

    M̂ ẍ = f̂_g + B̂ σ − Ĉᵀ λ̂,   Φ̂(x, t) = 0   (eqs. 13, 19)

M̂ of each segment is eq. (15) (:func:`natural_mass_block`). The joint reactions come from
each segment's own equations with the multipliers λ̂.

>>> from symbio.model import load_model
>>> eq = Natural(load_model("upper_limb")).derive()
>>> eq.coordinate_names[:2], eq.constraint_names
(['x_S', 'y_S'], ['length_S1', 'length_S2', 'S_x', 'S_y'])
"""

from __future__ import annotations

from typing import Any

import numpy as np

from symbio.formulations._sympy import sp
from symbio.formulations.base import (
    R90,
    ConstrainedEquations,
    ConstrainedFormulation,
    Lazy,
    SupportMotion,
    applied_loads,
    distribution,
    gravity_and_loads,
    local_point,
    on_angle,
)
from symbio.formulations.parameters import ModelSymbols
from symbio.geometry.algebra import symbolic
from symbio.geometry.frames import BodyFrame, UnitVectorFrames, support_frame
from symbio.geometry.tree import NaturalLayout, natural_layout

__all__ = ["Natural", "natural_mass_block"]


def natural_mass_block(m, xi, eta, J, l) -> Any:
    """4×4 mass matrix of a segment in its basic points (P, Q) — seed 004 eq. (15).

    From T = ½ m |ṙ_C|² + ½ J_C θ̇² with r_C = P + C_c (Q − P), C_c = (ξ/l) I + (η/l) R and
    θ̇² = |Q̇ − Ṗ|²/l²: M̂ᵢ = m [I − C_c, C_c]ᵀ[I − C_c, C_c] + (J_C/l²)[−I, I]ᵀ[−I, I],
    which is eq. (15) with μ = mξ/l, ν = mη/l and j = (J_C + m(ξ² + η²))/l², the inertia
    about the proximal point over l².
    """
    I2 = sp.eye(2)
    Cc = (xi / l) * I2 + (eta / l) * R90()
    G = sp.Matrix.hstack(I2 - Cc, Cc)
    H = sp.Matrix.hstack(-I2, I2)
    return m * (G.T * G) + (J / l**2) * (H.T * H)


def acceleration_constraint_rhs(Phi, C, x, xd, support: SupportMotion) -> Any:
    """Φ̈ = C ẍ + Ċẋ + Φ_tt = 0  ⇒  C ẍ = −Ċẋ − (∂Φ/∂r_S) r̈_S (Φ is linear in r_S, so
    the mixed terms of the r_S dependence of C vanish)."""
    rhs = -support.time_derivative(C * sp.Matrix(xd), x, xd)
    if support.inputs:
        rhs -= Phi.jacobian(list(support.r)) * support.rdd
    return rhs


class Natural(ConstrainedFormulation):
    """Basic points P, Q of every segment; distance constraints and joint ties."""

    name = "natural"
    title = "natural coordinates x of the basic points (seed 004 §3.2)"
    order = 30

    @property
    def layout(self) -> NaturalLayout:
        return natural_layout(self.model)

    def coordinate_names(self) -> list[str]:
        return self.layout.coordinate_names()

    def coordinate_keys(self) -> list[str]:
        layout = self.layout
        keys = [
            f"joints.{name}" if name in layout.tied else f"segments.{body}"
            for name, body, _ in layout.points
        ]
        return [k for k in keys for _ in range(2)]

    def frames(self, symbols: ModelSymbols, x: list, support: SupportMotion) -> UnitVectorFrames:
        """Frames from x: origin P, u = (Q − P)/l."""
        alg = symbolic()
        layout = self.layout
        bodies = {self.model.support.name: support_frame(tuple(support.r), alg)}

        def pt(k: int) -> tuple:
            return (x[2 * k], x[2 * k + 1])

        for seg in self.model.segments:
            p, qv = pt(layout.P[seg.name]), pt(layout.Q[seg.name])
            u = alg.scale(1 / symbols.segments[seg.name].l, alg.sub(qv, p))
            bodies[seg.name] = BodyFrame(p, u, alg.atan2(u[0], -u[1]), alg)
        return UnitVectorFrames(self.model, bodies, symbols.joint_at, alg)

    def joint_rates(self, eq) -> Any:
        """θ̇_J = φ̇_child − φ̇_parent with φ̇ = (d × ḋ)/(d · d) of each body's axis d = Q − P:
        the derivative of its angle atan2(d_y, d_x), exact also where measured points put
        |d| off the segment's length (the support does not turn)."""
        layout = self.layout
        rate: dict[str, Any] = {self.model.support.name: sp.Integer(0)}
        for seg in self.model.segments:
            p, q = layout.P[seg.name], layout.Q[seg.name]
            d = (eq.q[2 * q] - eq.q[2 * p], eq.q[2 * q + 1] - eq.q[2 * p + 1])
            dd = (eq.qd[2 * q] - eq.qd[2 * p], eq.qd[2 * q + 1] - eq.qd[2 * p + 1])
            rate[seg.name] = (d[0] * dd[1] - d[1] * dd[0]) / (d[0] ** 2 + d[1] ** 2)
        return sp.Matrix([rate[j.child] - rate[j.parent] for j in self.model.joints])

    def _on_points(self, symbols: ModelSymbols, body: str, at, force, let2=None) -> Any:
        """The generalized force on (P, Q) of ``body`` of ``force`` at its local point
        ``at`` = (ξ, η): r = P + ξu + ηRu with u = (Q − P)/l, so ∂r/∂Q = (ξI + ηR)/l and
        ∂r/∂P = I − ∂r/∂Q — the point's share g = (ξF − ηRF)/l on Q, F − g on P (the
        virtual work of F, written out: no Jacobians). ``let2`` names g (a program)."""
        xi, eta = at
        l = symbols.segments[body].l
        fx, fy = force
        g = ((xi * fx + eta * fy) / l, (xi * fy - eta * fx) / l)
        if let2 is not None:
            g = let2(f"g_{body}", g)
        return sp.Matrix([fx - g[0], fy - g[1], g[0], g[1]])

    def _at_local(self, symbols: ModelSymbols, frames, n: int, let2=None):
        """``force_at_local(body, at, force)``: :meth:`_on_points` on the rows of the body's
        basic points (x in the layout's order); zero on the support."""
        layout = self.layout

        def force_at_local(body, at, force) -> Any:
            out = sp.zeros(n, 1)
            if body in frames.fixed:
                return out
            own = self._on_points(symbols, body, at, force, let2)
            for k, i in enumerate((layout.P[body], layout.Q[body])):
                out[2 * i] += own[2 * k]
                out[2 * i + 1] += own[2 * k + 1]
            return out

        return force_at_local

    def gravity_and_loads(self, symbols: ModelSymbols, frames, coords) -> Any:
        return gravity_and_loads(self.model, symbols, len(coords),
                                 self._at_local(symbols, frames, len(coords)), frames)

    def distribution(self, symbols: ModelSymbols, frames, coords, muscles, let2=None) -> Any:
        at_local = self._at_local(symbols, frames, len(coords), let2)
        return distribution(
            self.model, symbols, muscles, len(coords),
            lambda body, at, force: at_local(body, frames[body].local(at), force),
            on_angle(frames, coords),
            at_local,
        )

    def _derive(self, symbols: ModelSymbols) -> ConstrainedEquations:
        model = self.model
        support = SupportMotion.of(symbols)
        layout = self.layout
        x, xd, xdd = self.coordinate_symbols()
        frames = self.frames(symbols, x, support)
        n = len(x)

        def seg_index(seg: str) -> list[int]:
            a, b = layout.P[seg], layout.Q[seg]
            return [2 * a, 2 * a + 1, 2 * b, 2 * b + 1]

        M = sp.zeros(n, n)
        for seg in model.segments:
            m, xi, eta, J = symbols.lumped_inertia(seg.name)
            block = natural_mass_block(m, xi, eta, J, symbols.segments[seg.name].l)
            idx = seg_index(seg.name)
            for a in range(4):
                for b in range(4):
                    M[idx[a], idx[b]] += block[a, b]
        fg = self.gravity_and_loads(symbols, frames, x)
        muscles = self.muscle_geometry(symbols, frames)
        # B̂ and the reactions are written in the pieces' unit vectors as intermediates
        # (the kernels' programs); the equations' own are those with the vectors put in
        steps, _, let2 = self.namer(symbols, "mf")
        named = self.named_forces(muscles, let2)
        B_named = self.distribution(symbols, frames, x, named, let2)

        # constraints (eq. 14): constant distances first, then the joints' ties and drivers
        alg = frames.alg
        rows, cnames = [], []
        for seg in model.segments:
            qv = (x[2 * layout.Q[seg.name]], x[2 * layout.Q[seg.name] + 1])
            d = alg.sub(qv, frames[seg.name].origin)
            rows.append(alg.dot(d, d) - symbols.segments[seg.name].l ** 2)
            cnames.append(f"length_{seg.name}")
        for jn in layout.tied:
            j = model.joint(jn)
            d = alg.sub(frames[j.child].origin, frames.joint_centre(jn))
            rows += [d[0], d[1]]
            cnames += [f"{jn}_x", f"{jn}_y"]
        Phi = sp.Matrix(rows)
        C = Phi.jacobian(x)
        rhs = acceleration_constraint_rhs(Phi, C, x, xd, support)
        lam = [sp.Symbol(f"lambda_{c}", real=True) for c in cnames]

        # reactions: the force on each segment from its parent at P, from the segment's own
        # equations M̂ᵢẍᵢ = f̂ᵢ + B̂ᵢσ − Ĉᵢᵀλ̂ᵢ + [R; 0]  (its own distance constraint only)
        sigma = self.sigma_symbols()
        reactions = {}
        n_len = len(model.segments)
        for k, seg in enumerate(model.segments):
            idx = seg_index(seg.name)
            own = [x[i] for i in idx]
            m, xi, eta, J = symbols.lumped_inertia(seg.name)
            f_own = self._on_points(symbols, seg.name, (xi, eta), (0, -m * symbols.g))
            for body, lxi, leta, fx, fy in applied_loads(symbols, frames):
                if body == seg.name:
                    f_own += self._on_points(symbols, body, (lxi, leta), (fx, fy))
            for mus, geo, s in zip(model.muscles, named, sigma, strict=True):
                A = symbols.muscles[mus.name].A
                for f in geo.forces:
                    if f.body == seg.name:
                        f_own += A * s * self._on_points(symbols, f.body, local_point(frames, f),
                                                         f.force, let2)
                    j_along = model.joint(f.joint) if f.along is not None else None
                    if j_along is not None and seg.name in (j_along.parent, j_along.child):
                        # a moving point's work along its own motion, on the two segments
                        # whose axes make the joint's angle
                        value = f.force[0] * f.along[0] + f.force[1] * f.along[1]
                        f_own += A * s * value * sp.Matrix(
                            [frames.relative_angle(f.joint)]).jacobian(own).T
            block = natural_mass_block(m, xi, eta, J, symbols.segments[seg.name].l)
            acc = sp.Matrix([xdd[i] for i in idx])
            C_own = sp.Matrix([rows[k]]).jacobian(own)
            resid = block * acc - f_own + C_own.T * lam[k]
            # a child tied at an interior point of this segment pulls on it through its tie
            # multipliers: that force is known from λ̂ and must not be taken for the reaction
            for t, jn in enumerate(layout.tied):
                if model.joint(jn).parent == seg.name:
                    tie = sp.Matrix(rows[n_len + 2 * t : n_len + 2 * t + 2])
                    lam_tie = sp.Matrix(lam[n_len + 2 * t : n_len + 2 * t + 2])
                    resid += tie.jacobian(own).T * lam_tie
            reaction = resid[0:2, 0]
            jn = model.parent_joint(seg.name).name
            if model.joint(jn).location is not None:
                # a moving centre: the tie P − c(θ) = 0 also depends on P through θ, so P's
                # rows hold J_Pᵀ R with J_P = ∂tie/∂P; the reaction R is J_P⁻ᵀ of them
                t = layout.tied.index(jn)
                tie = sp.Matrix(rows[n_len + 2 * t : n_len + 2 * t + 2])
                J_P = tie.jacobian(own[0:2])
                a, b, c, d = J_P[0, 0], J_P[0, 1], J_P[1, 0], J_P[1, 1]
                # (J_Pᵀ)⁻¹ = [[d, −c], [−b, a]] / det
                det = a * d - b * c
                reaction = sp.Matrix([d * reaction[0] - c * reaction[1],
                                      -b * reaction[0] + a * reaction[1]]) / det
            reactions[seg.name] = reaction
        R_named = sp.Matrix.vstack(
            *[reactions[s.name] for s in model.segments if s.name in reactions])
        values: dict = {}  # each intermediate as an expression of x (they nest: g of w)
        for sym, expr in steps:
            values[sym] = expr.xreplace(values)
        return ConstrainedEquations(
            model=model,
            formulation=self,
            symbols=symbols,
            q=x,
            qd=xd,
            qdd=xdd,
            coordinate_names=self.coordinate_names(),
            support=support,
            sigma=sigma,
            mass_matrix=M,
            velocity_terms=sp.zeros(n, 1),
            gravity=fg,
            B=Lazy(lambda: B_named.xreplace(values)),
            frames=frames,
            muscles=muscles,
            reactions=Lazy(lambda: {k: v.xreplace(values) for k, v in reactions.items()}),
            constraints=Phi,
            constraint_jacobian=C,
            constraint_rhs=rhs,
            constraint_names=cnames,
            lambdas=lam,
            programs={"B": (B_named, steps), "reactions": (R_named, steps)},
        )

    # ------------------------------------------------------------------------ runtime
    def coordinates(self, trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, ẋ, ẍ of the basic points, from the trajectory's body points (exactly from φ
        and r_S, or a :class:`~symbio.motion.measured.MeasuredTrajectory`'s markers)."""
        return trajectory.points(self.point_coordinates())

    def point_coordinates(self) -> list[tuple[str, tuple[float, float]]]:
        return [(body, at) for _, body, at in self.layout.points]
