"""The structured programs the kernels are emitted from (composite-body mass matrix,
Newton–Euler velocity terms, gravity, inverse dynamics and reactions) equal the expanded
projections of seed 004 eq. (10)–(11) — M̄ = DᵀMD, d̄ = DᵀMγ, f̄_g = Dᵀf_g, λ* — derived
independently from the free bodies, on random states of models with point masses, loads,
an off-distal joint, a moving support, a moving joint centre and a branched tree."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.formulations import derive
from symbio.formulations.numeric import Evaluator
from symbio.model import load_model, set_parameter
from symbio.model.functions import lower_splines
from tests.formulations._states import random_state


def _off_distal():
    from symbio.model.library import planar_chain

    m = planar_chain(3, muscles_per_segment=3, moving_support=False, seed=11, extras=True)
    return set_parameter(m, "joints.J2.at", [0.93 * m.segment("S1").length, 0.01])


def _chain():
    from symbio.model.library import planar_chain

    return planar_chain(4, muscles_per_segment=3, moving_support=True, seed=4)


MODELS = {
    "upper_limb_oi": lambda: load_model("upper_limb_oi"),
    "chain4": _chain,
    "chain3_off_distal": _off_distal,
    "moving_knee": lambda: load_model("tests/data/moving_knee.toml"),
    "branched": lambda: load_model("tests/data/branched.toml"),  # a tree, not a chain
}


def _run_program(steps, output, values: dict) -> np.ndarray:
    """The program evaluated in floats, one assignment after the other."""
    env = dict(values)
    for sym, expr in steps:  # spline calls (moving centres) as their Piecewise cubics
        env[sym] = sp.Float(float(lower_splines(expr).xreplace(env)), 30)
    return np.array([[float(lower_splines(sp.sympify(e)).xreplace(env)) for e in row]
                     for row in sp.Matrix(output).tolist()])


@pytest.mark.parametrize("coords", ["absolute_angles", "joint_angles"])
@pytest.mark.parametrize("name", list(MODELS))
def test_programs_equal_the_expanded_projections(name, coords):
    model = MODELS[name]()
    eq = derive(model, coords)
    ev = Evaluator(eq)
    specs = [k for k in eq.formulation.kernel_specs(eq) if k.references]
    structured = {k.name for k in specs}
    expect = {"velocity_terms", "gravity", "inverse_dynamics", "static_terms", "reactions"}
    if not any(j.location is not None for j in model.joints):
        expect.add("mass_matrix")
    assert expect <= structured, structured
    rng = np.random.default_rng(3)
    prescribed = bool(eq.support.inputs)
    T = np.eye(model.dof)
    if coords == "joint_angles":
        segs = [s.name for s in model.segments]
        for i, s in enumerate(model.segments):
            p = model.parent_joint(s.name).parent
            if p in segs:
                T[i, segs.index(p)] = -1
    defaults = eq.symbols.parameters.defaults()
    for _ in range(3):
        st = random_state(model, rng, prescribed)
        q, qd, qdd = T @ st["q"], T @ st["qd"], T @ st["qdd"]
        values = dict(defaults)
        values.update(zip(eq.q, q, strict=True))
        values.update(zip(eq.qd, qd, strict=True))
        values.update(zip(eq.qdd, qdd, strict=True))
        values.update(zip(eq.sigma, st["sigma"], strict=True))
        kw = dict(q=q, qd=qd, qdd=qdd, sigma=st["sigma"])
        if prescribed:
            values.update(zip(eq.support.inputs, [*st["r"], *st["rd"], *st["rdd"]], strict=True))
            kw.update(r=st["r"], rd=st["rd"], rdd=st["rdd"])
        for spec in specs:
            for out, expr in spec.outputs:
                if out not in spec.references:
                    continue
                exact = {k: sp.Float(v, 30) for k, v in values.items()}
                got = _run_program(spec.intermediates, expr, exact)
                ref = ev(spec.references[out](), **kw)
                scale = max(1.0, float(np.abs(ref).max()))
                assert np.abs(got - ref).max() <= 1e-10 * scale, (spec.name, out, got, ref)
