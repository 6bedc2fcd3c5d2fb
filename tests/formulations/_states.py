"""Shared helpers for the formulation tests: random consistent states in every set, and
the maps from absolute angles φ to the natural and absolute coordinates (written here,
from the absolute-angle frames, independently of those formulations)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from symbio.formulations import Equations, derive
from symbio.formulations.numeric import Evaluator
from symbio.geometry.tree import natural_layout
from symbio.model import Model


def natural_points(model: Model, eq: Equations) -> sp.Matrix:
    """x (the basic points P and Q of every segment) as expressions of an angle set's q."""
    layout = natural_layout(model)
    rows: list = []
    for k in range(len(layout.points)):
        seg = next(s.name for s in model.segments if k in (layout.Q[s.name], layout.P[s.name]))
        if layout.Q[seg] == k:
            pt = eq.frames.point(seg, (eq.symbols.segments[seg].l, 0))
        else:
            pt = eq.frames[seg].origin
        rows += [pt[0], pt[1]]
    return sp.Matrix(rows)


def absolute_coordinates(model: Model, eq: Equations) -> sp.Matrix:
    """p = (x_C, y_C, θ) of every segment as expressions of an angle set's q."""
    rows: list = []
    for seg in model.segments:
        _, xi, eta, _ = eq.symbols.lumped_inertia(seg.name)
        rc = eq.frames.point(seg.name, (xi, eta))
        rows += [rc[0], rc[1], eq.frames[seg.name].angle]
    return sp.Matrix(rows)


def _chain_derivatives(eq: Equations, x: sp.Matrix):
    """x(q, r_S), ẋ and ẍ as expressions of q, q̇, q̈ and the support inputs."""
    q, qd, qdd, s = eq.q, eq.qd, eq.qdd, eq.support
    xd = x.jacobian(q) * sp.Matrix(qd)
    if s.inputs:
        xd += x.jacobian(list(s.r)) * s.rd
    xdd = xd.jacobian(q) * sp.Matrix(qd) + xd.jacobian(qd) * sp.Matrix(qdd)
    if s.inputs:
        xdd += xd.jacobian(list(s.r)) * s.rd + xd.jacobian(list(s.rd)) * s.rdd
    return x, xd, xdd


@dataclass
class AllSets:
    """The four coordinate sets of one model, with maps from absolute angles φ."""

    model: Model
    eqs: dict[str, Equations]
    ev: dict[str, Evaluator]
    maps: dict[str, tuple[sp.Matrix, sp.Matrix, sp.Matrix]]

    @classmethod
    def of(cls, model: Model, matrix_r: bool = False) -> AllSets:
        eqs = {c: derive(model, c) for c in ("joint", "relative", "natural", "absolute")}
        J = eqs["joint"]
        maps = {
            "natural": _chain_derivatives(J, natural_points(model, J)),
            "absolute": _chain_derivatives(J, absolute_coordinates(model, J)),
        }
        if matrix_r:  # natural coordinates too, with more kernels
            eqs["matrix_r"] = derive(model, "matrix_r")
            maps["matrix_r"] = maps["natural"]
        return cls(model, eqs, {c: Evaluator(e) for c, e in eqs.items()}, maps)

    def relative_matrix(self) -> np.ndarray:
        """T with θ = T φ (θ_J = φ_child − φ_parent)."""
        names = [s.name for s in self.model.segments]
        T = np.zeros((len(names), len(names)))
        for i, s in enumerate(self.model.segments):
            j = self.model.parent_joint(s.name)
            T[i, i] = 1.0
            if j.parent in names:
                T[i, names.index(j.parent)] = -1.0
        return T


def random_angles(model: Model, rng: np.random.Generator) -> np.ndarray:
    """Absolute angles φ whose relative angles θ lie inside every joint's range."""
    phi: dict[str, float] = {model.support.name: 0.0}
    for seg in model.segments:
        j = model.parent_joint(seg.name)
        lo, hi = j.range
        phi[seg.name] = phi[j.parent] + rng.uniform(lo, hi)
    return np.array([phi[s.name] for s in model.segments])


def random_state(model: Model, rng: np.random.Generator, prescribed: bool) -> dict:
    """Random φ (joint ranges respected), φ̇, φ̈, σ and support motion."""
    n = model.dof
    st = {
        "q": random_angles(model, rng),
        "qd": rng.normal(0.0, 2.0, n),
        "qdd": rng.normal(0.0, 5.0, n),
        "sigma": rng.uniform(0.0, 7.5e5, len(model.muscles)),
    }
    if prescribed:
        st.update(r=rng.normal(0, 0.1, 2), rd=rng.normal(0, 1, 2), rdd=rng.normal(0, 3, 2))
    return st


def support_only(st: dict) -> dict:
    return {k: st[k] for k in ("r", "rd", "rdd", "sigma") if k in st}
