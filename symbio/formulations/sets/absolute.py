"""Absolute coordinates (seed 004, eq. 2): p = (x_C, y_C, θ) of each segment's lumped
centre of mass, the free-body equations of :mod:`symbio.formulations.bodies` and two joint
constraints per joint, Φ_J = r_J(from the parent) − r_J(from the child) = 0, whose
multiplier is the force on the child from its parent:

    M p̈ = f_g + B σ − Cᵀ λ,   Φ(p, t) = 0

>>> from symbio.model import load_model
>>> Absolute(load_model("upper_limb")).coordinate_names()[:3]
['xC_S1', 'yC_S1', 'th_S1']
"""

from __future__ import annotations

import numpy as np

from symbio.formulations._sympy import sp
from symbio.formulations.base import ConstrainedEquations, ConstrainedFormulation, SupportMotion
from symbio.formulations.bodies import body_coordinate_names, body_equations
from symbio.formulations.parameters import ModelSymbols
from symbio.formulations.sets.natural import acceleration_constraint_rhs
from symbio.geometry.constants import ModelConstants

__all__ = ["Absolute"]


class Absolute(ConstrainedFormulation):
    """p = (x_C, y_C, θ) per segment, with joint constraints."""

    name = "absolute"
    title = "absolute coordinates p = (x_C, y_C, θ) of the centres of mass (seed 004 eq. 2)"
    order = 40

    def coordinate_names(self) -> list[str]:
        return body_coordinate_names(self.model)

    def coordinate_keys(self) -> list[str]:
        return [f"segments.{s.name}" for s in self.model.segments for _ in range(3)]

    def _derive(self, symbols: ModelSymbols) -> ConstrainedEquations:
        model = self.model
        support = SupportMotion.of(symbols)
        q, qd, qdd = self.coordinate_symbols()
        core = body_equations(model, symbols, q, support)
        frames = core.frames
        alg = frames.alg
        rows, cnames = [], []
        for j in model.joints:
            d = alg.sub(frames.joint_centre(j.name), frames[j.child].origin)
            rows += [d[0], d[1]]
            cnames += [f"{j.name}_x", f"{j.name}_y"]
        Phi = sp.Matrix(rows)
        C = Phi.jacobian(q)
        rhs = acceleration_constraint_rhs(Phi, C, q, qd, support)
        lam = [sp.Symbol(f"lambda_{c}", real=True) for c in cnames]
        reactions = {j.child: sp.Matrix(lam[2 * k : 2 * k + 2]) for k, j in enumerate(model.joints)}
        return ConstrainedEquations(
            model=model,
            formulation=self,
            symbols=symbols,
            q=q,
            qd=qd,
            qdd=qdd,
            coordinate_names=self.coordinate_names(),
            support=support,
            sigma=self.sigma_symbols(),
            mass_matrix=core.M,
            velocity_terms=sp.zeros(len(q), 1),
            gravity=core.f_g,
            B=core.B,
            frames=frames,
            muscles=core.muscles,
            reactions=reactions,
            constraints=Phi,
            constraint_jacobian=C,
            constraint_rhs=rhs,
            constraint_names=cnames,
            lambdas=lam,
        )

    # ------------------------------------------------------------------------ runtime
    def coordinates(self, trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_C, y_C, φ) of every segment's lumped centre of mass, exactly from φ and r_S."""
        c = ModelConstants.numeric(self.model)
        pts = [(s.name, c.lumped_inertia(s.name)[1:3]) for s in self.model.segments]
        pos, vel, acc = trajectory.points(pts)
        out = []
        for xy, ang in ((pos, trajectory.phi), (vel, trajectory.phi_d), (acc, trajectory.phi_dd)):
            K, n = ang.shape
            cols = np.empty((K, 3 * n))
            cols[:, 0::3], cols[:, 1::3], cols[:, 2::3] = xy[:, 0::2], xy[:, 1::2], ang
            out.append(cols)
        return tuple(out)
