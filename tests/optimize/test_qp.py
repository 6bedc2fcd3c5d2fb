"""p = 2 (QP): against an exhaustive active-set reference, scipy, KKT; forms and solvers agree."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import LinearConstraint, minimize

from symbio.optimize import Cost, StaticOptimization, check_kkt

from ._problems import SIGMA_MAX, brute_force_qp, natural_equivalent, random_joint

TOL = 1e-7  # relative to σ_max


def reference(pb, cost):
    w = cost.weights(pb)
    return np.array([brute_force_qp(pb.B[k], pb.tau[k], w[k] ** 2, pb.sigma_min[k],
                                    pb.sigma_max[k]) for k in range(pb.n_frames)])


@pytest.mark.parametrize("kind", ["stress", "force", "relative"])
@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_qp_equals_exhaustive_active_set(kind, form):
    rng = np.random.default_rng(1)
    pb, _ = random_joint(rng, K=15, n=2, m=5)
    cost = Cost(kind, 2)
    sol = StaticOptimization(cost, form=form).solve(pb)
    assert sol.ok, sol.summary()
    ref = reference(pb, cost)
    np.testing.assert_allclose(sol.sigma / SIGMA_MAX, ref / SIGMA_MAX, atol=TOL)
    n_active = int(np.sum(sol.at_lower.any(axis=1) | sol.at_upper.any(axis=1)))
    assert n_active >= 5  # the comparison includes frames with active bounds
    rep = check_kkt(pb, cost, sol, tol=1e-7)
    assert rep.all_ok, rep.summary()


@pytest.mark.parametrize("method", ["SLSQP", "trust-constr"])
def test_qp_equals_scipy_minimize(method):
    rng = np.random.default_rng(2)
    pb, _ = random_joint(rng, K=4, n=2, m=5)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    for k in range(pb.n_frames):
        A = pb.B[k] * SIGMA_MAX  # in u = σ/σ_max
        if method == "SLSQP":
            cons = {"type": "eq", "fun": lambda u, A=A, k=k: A @ u - pb.tau[k],
                    "jac": lambda u, A=A: A}
            opts = {"ftol": 1e-15, "maxiter": 1000}
            atol = 1e-6
        else:  # interior point: less accurate where bounds are active
            cons = LinearConstraint(A, pb.tau[k], pb.tau[k])
            opts = {"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000}
            atol = 1e-4
        r = minimize(lambda u: u @ u, np.full(5, 0.5), jac=lambda u: 2 * u,
                     hess=(lambda u: 2 * np.eye(5)) if method != "SLSQP" else None,
                     method=method, constraints=[cons], bounds=[(0, 1)] * 5, options=opts)
        np.testing.assert_allclose(sol.sigma[k] / SIGMA_MAX, r.x, atol=atol)


@pytest.mark.parametrize("solver", ["daqp", "qpoases", "proxqp", "osqp", "ipopt"])
def test_qp_solvers_agree(solver):
    rng = np.random.default_rng(3)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    cost = Cost("stress", 2)
    sol = StaticOptimization(cost, solver=solver).solve(pb)
    assert sol.ok, sol.summary()
    atol = 1e-5 if solver in ("osqp", "ipopt") else TOL
    np.testing.assert_allclose(sol.sigma / SIGMA_MAX, reference(pb, cost) / SIGMA_MAX,
                               atol=atol)


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
@pytest.mark.parametrize("orthonormal", [True, False])
def test_natural_form_gives_joint_solution(form, orthonormal):
    rng = np.random.default_rng(4)
    pb, _ = random_joint(rng, K=12, n=2, m=5)
    nat, X, y = natural_equivalent(rng, pb, N=6, orthonormal=orthonormal)
    cost = Cost("stress", 2)
    sj = StaticOptimization(cost, form=form).solve(pb)
    sn = StaticOptimization(cost, form=form).solve(nat)
    assert sj.ok and sn.ok, (sj.summary(), sn.summary())
    np.testing.assert_allclose(sn.sigma / SIGMA_MAX, sj.sigma / SIGMA_MAX, atol=1e-6)
    lam = np.einsum("klm,km->kl", X, sn.sigma) - y  # λ̂ = Xσ − y by construction
    np.testing.assert_allclose(sn.lambda_hat, lam, atol=1e-5 * np.abs(lam).max())
    rep = check_kkt(nat, cost, sn, tol=1e-6)
    assert rep.all_ok, rep.summary()


def test_natural_form_velocity_weights():
    """Power cost in the natural form: weights vary per frame, zero velocity allowed."""
    rng = np.random.default_rng(5)
    pb, _ = random_joint(rng, K=8, n=2, m=5, velocity=True)
    nat, _, _ = natural_equivalent(rng, pb, N=5)
    cost = Cost("power", 2)
    sj = StaticOptimization(cost).solve(pb)
    sn = StaticOptimization(cost).solve(nat)
    st = StaticOptimization(cost, form="trajectory").solve(nat)
    np.testing.assert_allclose(sn.sigma / SIGMA_MAX, sj.sigma / SIGMA_MAX, atol=1e-6)
    np.testing.assert_allclose(st.sigma / SIGMA_MAX, sj.sigma / SIGMA_MAX, atol=1e-6)
    np.testing.assert_allclose(sj.sigma / SIGMA_MAX, reference(pb, cost) / SIGMA_MAX, atol=TOL)


def test_two_identical_muscles_share_equally():
    from symbio.optimize import JointProblem

    pb = JointProblem(B=[[[0.03 * 5e-4, 0.03 * 5e-4]]], tau=[[6.0]], pcsa=[5e-4, 5e-4],
                      sigma_min=0.0, sigma_max=1e6)
    for kind in ("stress", "force", "relative"):
        sol = StaticOptimization(Cost(kind, 2)).solve(pb)
        # each carries half: σ = τ / (2 r A) = 2e5 Pa
        np.testing.assert_allclose(sol.sigma, [[2e5, 2e5]], rtol=1e-10)


def test_relative_cost_by_hand():
    """min Σ(σ_j/σmax_j)² s.t. Σ c_j σ_j = τ ⇒ σ_j = τ c_j σmax_j² / Σ c_k² σmax_k²."""
    from symbio.optimize import JointProblem

    pcsa = np.array([4e-4, 6e-4])
    r = np.array([0.02, 0.04])
    smax = np.array([1e6, 0.5e6])
    c = r * pcsa
    tau = 5.0
    pb = JointProblem(B=[[c]], tau=[[tau]], pcsa=pcsa, sigma_min=0.0, sigma_max=smax)
    sol = StaticOptimization(Cost("relative", 2)).solve(pb)
    expect = tau * c * smax**2 / np.sum(c**2 * smax**2)
    np.testing.assert_allclose(sol.sigma[0], expect, rtol=1e-10)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(1, 3), m=st.integers(3, 6))
def test_property_random_qps(seed, n, m):
    rng = np.random.default_rng(seed)
    pb, _ = random_joint(rng, K=3, n=n, m=m)
    cost = Cost("stress", 2)
    sol = StaticOptimization(cost).solve(pb)
    assert sol.ok
    np.testing.assert_allclose(sol.sigma / SIGMA_MAX, reference(pb, cost) / SIGMA_MAX, atol=TOL)
    assert check_kkt(pb, cost, sol, tol=1e-7).all_ok


@pytest.mark.parametrize("rows", [1, 2, 3])
def test_schur_complement_kkt_equals_the_full_system(rows):
    """The joint form's KKT systems by the rows × rows Schur complement equal the full
    (nz + rows)² systems, on random active sets — including sets that leave fewer free
    variables than rows (singular A W Aᵀ), which the full system takes per frame."""
    from symbio.optimize.backends.active_set import _kkt_fixed, _kkt_full_solution
    from symbio.optimize.backends.conic import ConicData

    rng = np.random.default_rng(rows)
    K, nz = 400, 6
    A = rng.normal(size=(K, rows, nz))
    h = rng.uniform(0.5, 2.0, size=(K, nz))
    g = rng.normal(size=(K, nz))
    b = rng.normal(size=(K, rows))
    lo, hi = np.zeros((K, nz)), np.ones((K, nz))
    data = ConicData(h, g, A, b, b, lo, hi)
    act_lo = rng.random((K, nz)) < 0.35
    act_hi = (rng.random((K, nz)) < 0.35) & ~act_lo
    act_lo[:20] = True  # every variable fixed: singular, decided by the full system
    act_hi[:20] = False
    z, grad = _kkt_fixed(data, act_lo, act_hi)
    z_full, nu_full = _kkt_full_solution(data, act_lo, act_hi)
    both = np.isfinite(z_full).all(axis=1)
    assert both.sum() > 300 and not both[:20].any()
    np.testing.assert_allclose(z[both], z_full[both], rtol=1e-9, atol=1e-9)
    assert np.array_equal(np.isfinite(z).all(axis=1), both)
    grad_full = h * z_full + g + np.einsum("kin,ki->kn", A, nu_full)
    np.testing.assert_allclose(grad[both], grad_full[both], rtol=1e-8, atol=1e-8)
