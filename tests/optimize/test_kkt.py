"""The KKT checker accepts optima and rejects feasible non-optimal points (it can fail)."""

import dataclasses

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt

from ._problems import SIGMA_MAX, random_joint


def with_sigma(sol, sigma):
    return dataclasses.replace(sol, sigma=sigma, force=None)


@pytest.mark.parametrize("cost", [Cost("stress", 2), Cost("force", 3), Cost("stress", 1),
                                  Cost("minmax")], ids=str)
def test_feasible_non_optimal_points_are_rejected(cost):
    """The midpoint of the optimum and the random feasible σ* used to build τ satisfies the
    equations and the bounds but is not optimal (where σ* is not)."""
    rng = np.random.default_rng(50)
    pb, sig_star = random_joint(rng, K=8, n=2, m=6)
    sol = StaticOptimization(cost).solve(pb)
    assert check_kkt(pb, cost, sol, tol=1e-7).all_ok
    mid = 0.5 * (sol.sigma + sig_star)
    worse = cost.value(pb, mid) > sol.objective * (1 + 1e-6)
    assert worse.sum() >= 6
    rep = check_kkt(pb, cost, with_sigma(sol, mid), tol=1e-6)
    assert np.all(rep.primal < 1e-12) and np.all(rep.bounds == 0)  # feasible …
    assert not np.any(rep.ok[worse])  # … yet rejected


def test_wrong_sign_multiplier_is_rejected():
    """1 dof, two muscles: σ = (τ/c₁, 0) is feasible, muscle 2 at its lower bound; for p = 2
    that would need μ₂ < 0."""
    c = np.array([2e-5, 1e-5])
    pb = JointProblem(B=[[c]], tau=[[4.0]], pcsa=[1e-4, 1e-4], sigma_min=0.0, sigma_max=1e6)
    cost = Cost("stress", 2)
    sol = StaticOptimization(cost).solve(pb)
    assert check_kkt(pb, cost, sol).all_ok
    bad = with_sigma(sol, np.array([[4.0 / c[0], 0.0]]))
    rep = check_kkt(pb, cost, bad)
    assert rep.primal[0] < 1e-14 and not rep.ok[0] and rep.stationarity[0] > 1e-2


def test_primal_and_bound_violations_are_rejected():
    rng = np.random.default_rng(51)
    pb, _ = random_joint(rng, K=3, n=2, m=5)
    cost = Cost("stress", 2)
    sol = StaticOptimization(cost).solve(pb)
    sig = sol.sigma.copy()
    sig[0] *= 1.01  # equations violated
    sig[1, np.argmax(sig[1])] = 1.001 * SIGMA_MAX  # bound violated
    rep = check_kkt(pb, cost, with_sigma(sol, sig))
    assert rep.primal[0] > 1e-4 and rep.bounds[1] > 5e-4
    assert rep.ok.tolist() == [False, False, True]


def test_minmax_non_optimal_is_rejected():
    c = np.array([2e-5, 1e-5])
    pb = JointProblem(B=[[c]], tau=[[9.0]], pcsa=[1e-4, 1e-4], sigma_min=0.0, sigma_max=1e6)
    cost = Cost("minmax")
    sol = StaticOptimization(cost).solve(pb)
    assert check_kkt(pb, cost, sol).all_ok
    # feasible, but unequal activations (0.4, 0.1) are worse than (0.3, 0.3)
    rep = check_kkt(pb, cost, with_sigma(sol, np.array([[4e5, 1e5]])))
    assert not rep.ok[0] and rep.objective_gap[0] > 0.1


def test_unchecked_frames():
    c = np.array([2e-5, 1e-5])
    pb = JointProblem(B=[[c], [c]], tau=[[1.0], [1e3]], pcsa=[1e-4] * 2, sigma_min=0.0,
                      sigma_max=1e6)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    rep = check_kkt(pb, Cost("stress", 2), sol)
    assert rep.checked.tolist() == [True, False] and rep.all_ok and not rep.ok[1]
