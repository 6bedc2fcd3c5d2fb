"""Smooth costs (p ≠ 2) by Newton steps of exact QPs (symbio/optimize/backends/newton.py):
against a closed form, SciPy's SLSQP, IPOPT and the independent KKT check."""

import numpy as np
import pytest
from scipy.optimize import minimize

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt
from symbio.optimize import backends as bk

from ._problems import SIGMA_MAX, natural_equivalent, random_joint
from .synthetic_arm import flexion_task, natural_from_joint


def test_closed_form_of_one_equation():
    """min Σ σ_j³ s.t. Σ b_j σ_j = τ, σ ≥ 0 (b_j > 0, no upper bound reached): 3 σ_j² = ν b_j,
    so σ_j = τ √b_j / Σ b_k^{3/2}."""
    b = np.array([1.0, 2.0, 3.0, 0.5]) * 1e-5
    tau = 20.0
    pb = JointProblem(B=b[None, None, :], tau=[[tau]], pcsa=np.full(4, 1e-4),
                      sigma_min=0.0, sigma_max=1e9)
    sol = StaticOptimization(Cost("stress", 3)).solve(pb)
    assert sol.ok and sol.solver == "newton"
    expected = tau * np.sqrt(b) / np.sum(b ** 1.5)
    np.testing.assert_allclose(sol.sigma[0], expected, rtol=1e-12)


def _slsqp(pb, p, k):
    A = pb.B[k] * SIGMA_MAX  # in u = σ / σ_max
    m = A.shape[1]
    r = minimize(lambda u: np.sum(np.abs(u) ** p), np.full(m, 0.3),
                 jac=lambda u: p * np.abs(u) ** (p - 1) * np.sign(u), method="SLSQP",
                 constraints=[{"type": "eq", "fun": lambda u: A @ u - pb.tau[k],
                               "jac": lambda u: A}],
                 bounds=[(0.0, 1.0)] * m, options={"ftol": 1e-16, "maxiter": 2000})
    return r.x * SIGMA_MAX, float(np.sum(np.abs(r.x) ** p))


@pytest.mark.parametrize("p", [1.5, 3.0, 4.0])
def test_equals_scipy_and_passes_the_kkt_check(p):
    rng = np.random.default_rng(21)
    pb, _ = random_joint(rng, K=12, n=2, m=5)
    cost = Cost("stress", p)
    sol = StaticOptimization(cost).solve(pb)
    assert sol.ok, sol.summary()
    rep = check_kkt(pb, cost, sol, tol=1e-7)
    assert rep.all_ok, rep.summary()
    for k in range(pb.n_frames):
        ref, j_ref = _slsqp(pb, p, k)
        j = float(np.sum(np.abs(sol.sigma[k] / SIGMA_MAX) ** p))
        assert j <= j_ref * (1 + 1e-9) + 1e-14  # never worse than SLSQP
        if p <= 3.0:  # p = 4 is flat near σ = 0: σ is determined to the tolerance only
            np.testing.assert_allclose(sol.sigma[k] / SIGMA_MAX, ref / SIGMA_MAX, atol=1e-5)


@pytest.mark.parametrize("natural", [False, True])
@pytest.mark.parametrize("reserve", [None, 1.0])
def test_the_synthetic_task_as_ipopt_solves_it(natural, reserve):
    """Same objective as IPOPT's on every frame (Newton's never higher), every frame
    certified by check_kkt, and solved by Newton itself (no fallback)."""
    pb = flexion_task(90)
    if natural:
        pb = natural_from_joint(pb)
    cost = Cost("stress", 3)
    new = StaticOptimization(cost, reserve=reserve).solve(pb)
    ref = StaticOptimization(cost, reserve=reserve, solver="ipopt").solve(pb)
    assert new.ok and ref.ok and new.solver == "newton"
    np.testing.assert_allclose(new.objective, ref.objective, rtol=1e-8)
    assert np.all(new.objective <= ref.objective * (1 + 1e-12))
    np.testing.assert_allclose(new.sigma / SIGMA_MAX, ref.sigma / SIGMA_MAX, atol=1e-5)
    rep = check_kkt(pb, cost, new, tol=1e-7)
    assert rep.all_ok, rep.summary()
    assert new.iterations.max() <= 20


def test_natural_form_gives_the_joint_forms_forces():
    rng = np.random.default_rng(22)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    nat = natural_equivalent(rng, pb, N=6)[0]
    cost = Cost("force", 3)
    a = StaticOptimization(cost).solve(pb)
    b = StaticOptimization(cost).solve(nat)
    assert a.ok and b.ok
    np.testing.assert_allclose(b.sigma / SIGMA_MAX, a.sigma / SIGMA_MAX, atol=1e-7)


def test_frames_newton_leaves_go_to_ipopt(monkeypatch):
    real = bk.newton_active_set

    def leaves_frame_1(std, tol, *args, **kwargs):
        z, ok, its = real(std, tol, *args, **kwargs)
        ok = ok.copy()
        ok[1] = False
        return z, ok, its

    monkeypatch.setattr(bk, "newton_active_set", leaves_frame_1)
    pb = flexion_task(5)
    sol = StaticOptimization(Cost("stress", 3)).solve(pb)
    assert sol.ok and sol.solver == "newton + ipopt fallback on 1 frame(s)"


def test_newton_is_for_the_smooth_costs_only():
    with pytest.raises(ValueError, match="'newton' is for the smooth costs"):
        StaticOptimization(Cost("stress", 2), solver="newton").solve(flexion_task(3))
    with pytest.raises(ValueError, match="is an LP"):
        StaticOptimization(Cost("stress", 1), solver="newton").solve(flexion_task(3))


@pytest.mark.parametrize("reserve", [None, 1.0])
def test_every_frame_it_accepts_passes_the_kkt_check_at_p_near_one(reserve):
    """p = 1.1: ∇J is not Lipschitz at σ = 0 and an iterate can oscillate there with tiny
    steps; a frame is accepted on its KKT residual only (found in review: accepted on the
    step size with a residual of 4.5 %), the others go to IPOPT."""
    rng = np.random.default_rng(5)
    pb, _ = random_joint(rng, K=40, n=3, m=7)
    cost = Cost("stress", 1.1)
    sol = StaticOptimization(cost, reserve=reserve).solve(pb)
    assert sol.ok, sol.summary()
    rep = check_kkt(pb, cost, sol, tol=1e-7)
    assert rep.all_ok, rep.summary()
