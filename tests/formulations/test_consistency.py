"""The four coordinate sets describe the same mechanics (seed 004 §6.1, DESIGN.md):
for the same states and arbitrary muscle stresses they give the same accelerations,
the same muscle generalized forces after projection and the same joint reactions."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.model import load_model
from tests.formulations._states import AllSets, random_state, support_only

TOL = 1e-9

MODELS = {
    "upper_limb": lambda: load_model("upper_limb"),
    "upper_limb_oi": lambda: load_model("upper_limb_oi"),
    "upper_limb_m4split": lambda: load_model("upper_limb_m4split"),
}


def _chain(n: int):
    from symbio.model.library import planar_chain

    return planar_chain(n, muscles_per_segment=3, moving_support=True, seed=n)


def _off_distal():
    """Point masses, loads, a fixed support and a joint off its parent's distal end (its
    child point is then tied to the parent by linear constraints in natural coordinates)."""
    from symbio.model import set_parameter
    from symbio.model.library import planar_chain

    m = planar_chain(3, muscles_per_segment=3, moving_support=False, seed=11, extras=True)
    return set_parameter(m, "joints.J2.at", [0.93 * m.segment("S1").length, 0.01])


MODELS["chain3"] = lambda: _chain(3)
MODELS["chain6"] = lambda: _chain(6)
MODELS["chain3_off_distal"] = _off_distal
MODELS["branched"] = lambda: load_model("tests/data/branched.toml")  # a tree

_CACHE: dict[str, AllSets] = {}


def sets(name: str) -> AllSets:
    if name not in _CACHE:
        _CACHE[name] = AllSets.of(MODELS[name]())
    return _CACHE[name]


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.isfinite(a).all() and np.isfinite(b).all(), (a, b)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))


_APPLIED: dict[int, sp.Matrix] = {}


def _applied(eq) -> sp.Matrix:
    """f_g + B σ − d: the applied generalized forces, built once per set."""
    if id(eq) not in _APPLIED:
        _APPLIED[id(eq)] = eq.gravity + eq.B * sp.Matrix(eq.sigma) - eq.velocity_terms
    return _APPLIED[id(eq)]


def _forward(S: AllSets, coords: str, st: dict):
    """Accelerations and multipliers of a DAE set from its KKT system."""
    eq, ev = S.eqs[coords], S.ev[coords]
    x, xd, _ = S.maps[coords]
    force = _applied(eq)
    J = S.ev["joint"]
    xv = J(x, q=st["q"], **support_only(st)).ravel()
    xdv = J(xd, q=st["q"], qd=st["qd"], **support_only(st)).ravel()
    kw = dict(q=xv, qd=xdv, **support_only(st))
    M = ev(eq.mass_matrix, **kw)
    C = ev(eq.constraint_jacobian, **kw)
    f = ev(force, **kw).ravel()
    c = ev(eq.constraint_rhs, **kw).ravel()
    k = C.shape[0]
    K = np.block([[M, C.T], [C, np.zeros((k, k))]])
    sol = np.linalg.solve(K, np.r_[f, c])
    return xv, xdv, sol[: len(xv)], sol[len(xv) :]


@pytest.mark.parametrize("name", list(MODELS))
def test_same_accelerations_and_reactions(name):
    S = sets(name)
    Jq, Jev = S.eqs["joint"], S.ev["joint"]
    R, Rev = S.eqs["relative"], S.ev["relative"]
    T = S.relative_matrix()
    rng = np.random.default_rng(42)
    prescribed = bool(Jq.support.inputs)
    n_states = 100 if name.startswith("upper") else 25
    worst = {"relative": 0.0, "natural": 0.0, "absolute": 0.0, "reactions": 0.0}
    for _ in range(n_states):
        st = random_state(S.model, rng, prescribed)
        sup = support_only(st)
        # forward dynamics in absolute angles
        M = Jev(Jq.mass_matrix, q=st["q"])
        rhs = Jev(_applied(Jq), q=st["q"], qd=st["qd"], **sup).ravel()
        phidd = np.linalg.solve(M, rhs)
        # relative angles: θ = Tφ
        Mr = Rev(R.mass_matrix, q=T @ st["q"])
        rr = Rev(_applied(R), q=T @ st["q"], qd=T @ st["qd"], **sup).ravel()
        worst["relative"] = max(worst["relative"], _rel(np.linalg.solve(Mr, rr), T @ phidd))
        ref_reactions = {
            seg: Jev(expr, q=st["q"], qd=st["qd"], qdd=phidd, **sup).ravel()
            for seg, expr in Jq.reactions.items()
        }
        rel_reactions = {
            seg: Rev(expr, q=T @ st["q"], qd=T @ st["qd"], qdd=T @ phidd, **sup).ravel()
            for seg, expr in R.reactions.items()
        }
        for seg in ref_reactions:
            worst["reactions"] = max(
                worst["reactions"], _rel(rel_reactions[seg], ref_reactions[seg])
            )
        for coords in ("natural", "absolute"):
            st_acc = dict(st, qdd=phidd)
            xv, xdv, xdd, lam = _forward(S, coords, st_acc)
            _, _, xdd_map = S.maps[coords]
            expect = Jev(xdd_map, q=st["q"], qd=st["qd"], qdd=phidd, **sup).ravel()
            worst[coords] = max(worst[coords], _rel(xdd, expect))
            eq, ev = S.eqs[coords], S.ev[coords]
            for seg, expr in eq.reactions.items():
                got = ev(expr, q=xv, qd=xdv, qdd=xdd, lam=lam, **sup).ravel()
                worst["reactions"] = max(worst["reactions"], _rel(got, ref_reactions[seg]))
    print(f"{name}: worst relative differences over {n_states} states: {worst}")
    assert all(v < TOL for v in worst.values()), worst


@pytest.mark.parametrize("name", list(MODELS))
def test_muscle_generalized_forces_project(name):
    """B̄ = Dᵀ B (joint), = Tᵀ B̄_rel, and = (∂x/∂φ)ᵀ B̂ (natural), = (∂p/∂φ)ᵀ B (absolute)
    — invariant 3 of DESIGN.md."""
    S = sets(name)
    Jq, Jev = S.eqs["joint"], S.ev["joint"]
    T = S.relative_matrix()
    rng = np.random.default_rng(7)
    prescribed = bool(Jq.support.inputs)
    jac = {c: S.maps[c][0].jacobian(Jq.q) for c in ("natural", "absolute")}
    for _ in range(20):
        st = random_state(S.model, rng, prescribed)
        sup = support_only(st)
        Bbar = Jev(Jq.B, q=st["q"], **sup)
        Brel = S.ev["relative"](S.eqs["relative"].B, q=T @ st["q"], **sup)
        assert _rel(T.T @ Brel, Bbar) < TOL
        for c in ("natural", "absolute"):
            xv = Jev(S.maps[c][0], q=st["q"], **sup).ravel()
            Bx = S.ev[c](S.eqs[c].B, q=xv, **sup)
            G = Jev(jac[c], q=st["q"], **sup)
            assert _rel(G.T @ Bx, Bbar) < TOL, c
