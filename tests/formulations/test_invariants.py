"""The four muscle invariants of DESIGN.md, for every muscle of the upper limb, its
variants and a generated chain, in joint and natural coordinates:

1. the moment of the muscle's forces about each crossed joint (on the distal side)
   equals moment arm × F, and is zero about joints it does not cross;
2. its forces on all bodies sum to zero force and zero moment;
3. B̄ in relative angles has column A × moment arms (B̄ = DᵀB is checked against B̂ and B
   in test_consistency);
4. v = −dl/dt equals Σₖ rₖ θ̇ₖ.

Moment arms are also compared with central finite differences of the numeric path length
(symbio.geometry.posture), −∂l/∂θ, and an effective path's with its model polynomial."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from symbio.formulations import derive
from symbio.formulations.numeric import Evaluator
from symbio.geometry.posture import path_length
from symbio.model import EffectivePath, load_model
from tests.formulations._states import natural_points, random_angles


def cross2(a, b):
    return a[0] * b[1] - a[1] * b[0]


def fd_moment_arm(model, theta, muscle, joint, h=1e-3):
    """−∂l/∂θ_joint by fourth-order central differences of the numeric path length."""

    def length(dt: float) -> float:
        return path_length(model, dict(theta, **{joint: theta[joint] + dt}), muscle)

    return -(8 * (length(h) - length(-h)) - (length(2 * h) - length(-2 * h))) / (12 * h)

MODELS = {
    "upper_limb": "upper_limb",
    "upper_limb_oi": "upper_limb_oi",
    "upper_limb_m4split": "upper_limb_m4split",
}


def _load(name):
    if name == "chain3":
        from symbio.model.library import planar_chain

        return planar_chain(3, seed=3)
    return load_model(MODELS[name])


def _symbolic_checks(model, eq):
    """Per muscle: (per-joint moment − arm) expressions, net force, net moment."""
    out = []
    for geo in eq.muscles:
        net_f = sp.zeros(2, 1)
        net_m = sp.Integer(0)
        for f in geo.forces:
            net_f += sp.Matrix(f.force)
            net_m += cross2(f.at, f.force)
        per_joint = []
        for j in model.joints:
            centre = eq.frames[j.child].origin
            moment = sp.Integer(0)
            for f in geo.forces:
                if j.child in model.ancestors(f.body):
                    moment += cross2([a - c for a, c in zip(f.at, centre, strict=True)], f.force)
            per_joint.append(moment - geo.moment_arms.get(j.name, 0))
        out.append(sp.Matrix([*per_joint, net_f[0], net_f[1], net_m]))
    return out


@pytest.mark.parametrize("name", [*MODELS, "chain3"])
@pytest.mark.parametrize("coords", ["joint", "natural"])
def test_moments_and_internal_forces(name, coords):
    model = _load(name)
    J = derive(model, "joint")
    eq = J if coords == "joint" else derive(model, coords)
    ev = Evaluator(eq)
    jev = Evaluator(J)
    checks = _symbolic_checks(model, eq)
    if coords == "natural":
        x_of_phi = natural_points(model, J)
    rng = np.random.default_rng(3)
    sup = {"r": rng.normal(0, 0.1, 2)} if eq.support.inputs else {}
    worst = 0.0
    for _ in range(30):
        phi = random_angles(model, rng)
        q = phi if coords == "joint" else jev(x_of_phi, q=phi, **sup).ravel()
        for mus, expr in zip(model.muscles, checks, strict=True):
            val = ev(expr, q=q, **sup).ravel()
            assert np.isfinite(val).all(), mus.name
            worst = max(worst, float(np.abs(val).max()))
    assert worst < 1e-12, worst


@pytest.mark.parametrize("name", [*MODELS, "chain3"])
def test_moment_arms_match_independent_kinematics_and_B(name):
    model = _load(name)
    R = derive(model, "relative")
    ev = Evaluator(R)
    arms = sp.Matrix([[g.moment_arms.get(j.name, 0) for g in R.muscles] for j in model.joints])
    rng = np.random.default_rng(5)
    sup = {"r": rng.normal(0, 0.1, 2)} if R.support.inputs else {}
    A = np.array([m.pcsa for m in model.muscles])
    for _ in range(20):
        phi = random_angles(model, rng)
        theta = {}
        for i, s in enumerate(model.segments):
            j = model.parent_joint(s.name)
            parent = (
                [x.name for x in model.segments].index(j.parent)
                if j.parent in [x.name for x in model.segments]
                else None
            )
            theta[j.name] = phi[i] - (phi[parent] if parent is not None else 0.0)
        q = [theta[model.parent_joint(s.name).name] for s in model.segments]
        got = ev(arms, q=q, **sup)
        expect = np.array(
            [
                [
                    fd_moment_arm(model, theta, m, j.name)
                    if j.name in model.crossed_joints(m)
                    else 0.0
                    for m in model.muscles
                ]
                for j in model.joints
            ]
        )
        np.testing.assert_allclose(got, expect, rtol=1e-9, atol=1e-11)
        for i, j in enumerate(model.joints):  # effective paths: the model's own polynomial
            for k, m in enumerate(model.muscles):
                if isinstance(m.path, EffectivePath) and j.name in model.crossed_joints(m):
                    poly = m.path.crossing(j.name).signed_moment_arm(theta[j.name])
                    assert got[i, k] == pytest.approx(poly, rel=1e-10, abs=1e-13)
        expect = got
        # invariant 3 in relative angles: column j of B̄ is A_j × moment arms
        np.testing.assert_allclose(ev(R.B, q=q, **sup), expect * A, rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("name", [*MODELS, "chain3"])
def test_shortening_velocity(name):
    """Invariant 4: v = −dl/dt = Σₖ rₖ θ̇ₖ (relative angles, so θ̇ₖ are the velocities)."""
    model = _load(name)
    R = derive(model, "relative")
    ev = Evaluator(R)
    v = R.muscle_velocities()
    expect = sp.Matrix(
        [
            sum(
                (
                    g.moment_arms.get(model.parent_joint(s.name).name, 0) * qd
                    for s, qd in zip(model.segments, R.qd, strict=True)
                ),
                sp.Integer(0),
            )
            for g in R.muscles
        ]
    )
    rng = np.random.default_rng(11)
    sup = {"r": rng.normal(0, 0.1, 2), "rd": rng.normal(0, 1, 2)} if R.support.inputs else {}
    for _ in range(20):
        phi = random_angles(model, rng)
        T = np.eye(model.dof)
        names = [s.name for s in model.segments]
        for i, s in enumerate(model.segments):
            p = model.parent_joint(s.name).parent
            if p in names:
                T[i, names.index(p)] = -1
        q, qd = T @ phi, rng.normal(0, 2, model.dof)
        np.testing.assert_allclose(
            ev(v, q=q, qd=qd, **sup), ev(expect, q=q, qd=qd, **sup), rtol=1e-10, atol=1e-13
        )


def test_paper_moment_arm_values():
    """DESIGN.md check: BBC (m4) has ~47 mm at α = 90° and ~20 mm at α = 180°, derived."""
    model = load_model("upper_limb")
    R = derive(model, "relative")
    ev = Evaluator(R)
    m4 = R.muscle("m4")
    arm = sp.Matrix([m4.moment_arms["E"]])
    assert ev(arm, q=[0.3, math.pi / 2])[0, 0] == pytest.approx(0.04687, abs=2e-5)
    assert ev(arm, q=[0.3, 0.0])[0, 0] == pytest.approx(0.02004, abs=2e-5)
    assert ev(sp.Matrix([m4.moment_arms["S"]]), q=[0.3, 1.0])[0, 0] == pytest.approx(0.025)


@pytest.mark.parametrize("name", [*MODELS, "chain3"])
@pytest.mark.parametrize("coords", ["joint", "relative"])
def test_B_from_moment_arms_equals_DtB(name, coords):
    """Invariant 3, eq. (10): the emitted B̄ (from moment arms) equals DᵀB."""
    model = _load(name)
    eq = derive(model, coords)
    ev = Evaluator(eq)
    rng = np.random.default_rng(13)
    sup = {"r": rng.normal(0, 0.1, 2)} if eq.support.inputs else {}
    for _ in range(20):
        phi = random_angles(model, rng)
        if coords == "relative":
            names = [s.name for s in model.segments]
            T = np.eye(model.dof)
            for i, s in enumerate(model.segments):
                p = model.parent_joint(s.name).parent
                if p in names:
                    T[i, names.index(p)] = -1
            phi = T @ phi
        a, b = ev(eq.B, q=phi, **sup), ev(eq.B_projected, q=phi, **sup)
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-12 * np.abs(b).max())


def test_effective_path_length_against_table1_integrated_by_hand():
    """An effective path's length is not checked by invariant 4 (v = −dl/dt and Σ r θ̇ come
    from the same path): here the change of m1's length over an elbow flexion equals
    −∫ r dθ of seed 004's Table 1 cubic, integrated by hand (α = 180° − θ_E)."""
    model = load_model("upper_limb")
    a, b, c, d = 5.864e-05, -2.500e-02, 2.831e00, -2.760e01  # mm / deg^k, Table 1 m1

    def antiderivative(alpha: float) -> float:  # ∫ r dα [mm deg]
        return a * alpha**4 / 4 + b * alpha**3 / 3 + c * alpha**2 / 2 + d * alpha

    for e1, e2 in ((30.0, 90.0), (10.0, 140.0), (100.0, 45.0)):
        l1 = path_length(model, {"S": 0.2, "E": math.radians(e1)}, "m1")
        l2 = path_length(model, {"S": 0.2, "E": math.radians(e2)}, "m1")
        # dl = −r dθ; ∫_{θ1}^{θ2} r dθ_deg = R(α1) − R(α2), dθ_rad = π/180 dθ_deg, r in mm
        expect = -(antiderivative(180 - e1) - antiderivative(180 - e2)) * math.pi / 180 * 1e-3
        assert l2 - l1 == pytest.approx(expect, rel=1e-10, abs=1e-13)
