"""Infeasible frames are reported (never returned as solutions); reserves make them feasible."""

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt

from ._problems import SIGMA_MAX, natural_equivalent, random_joint

R_ARM = np.array([0.02, 0.03, 0.025])
PCSA = np.array([5e-4, 4e-4, 6e-4])
CAP = float(np.sum(R_ARM * PCSA * SIGMA_MAX))  # 37 N·m: Σ F_max × moment arm


def one_dof(taus):
    taus = np.asarray(taus, float)
    return JointProblem(B=np.tile(R_ARM * PCSA, (len(taus), 1, 1)), tau=taus[:, None],
                        pcsa=PCSA, sigma_min=0.0, sigma_max=SIGMA_MAX)


COSTS = [Cost("stress", 1), Cost("stress", 2), Cost("stress", 3), Cost("minmax"),
         Cost("relative", 2)]


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
@pytest.mark.parametrize("cost", COSTS, ids=lambda c: c.label())
def test_infeasible_frame_reported_with_residual(cost, form):
    taus = [10.0, CAP + 5.0, 20.0, -3.0]  # frame 1 beyond capacity, frame 3 needs pushing
    pb = one_dof(taus)
    sol = StaticOptimization(cost, form=form).solve(pb)
    assert sol.status.tolist() == ["optimal", "infeasible", "optimal", "infeasible"]
    # never returned as a solution
    assert np.all(np.isnan(sol.sigma[[1, 3]])) and np.all(np.isnan(sol.force[[1, 3]]))
    assert np.all(np.isnan(sol.objective[[1, 3]]))
    # the least achievable residual: all muscles at σ_max (frame 1), all at 0 (frame 3)
    assert sol.residual[1] == pytest.approx(5.0, rel=1e-8)
    assert sol.residual[3] == pytest.approx(3.0, rel=1e-8)
    assert sol.at_upper[1].all() and sol.at_lower[3].all()
    np.testing.assert_allclose(sol.sigma_least_violation[1], SIGMA_MAX, rtol=1e-9)
    # the feasible frames are solved as if alone
    alone = StaticOptimization(cost).solve(pb.subset([0, 2]))
    np.testing.assert_allclose(sol.sigma[[0, 2]] / SIGMA_MAX, alone.sigma / SIGMA_MAX,
                               atol=1e-6)
    assert not sol.ok and sol.infeasible_frames.tolist() == [1, 3]


def test_infeasible_two_dof_and_natural():
    rng = np.random.default_rng(30)
    pb, _ = random_joint(rng, K=6, n=2, m=5)
    tau = pb.tau.copy()
    tau[2] *= 50.0  # far outside the feasible set
    pb = JointProblem(pb.B, tau, pb.pcsa, pb.sigma_min, pb.sigma_max)
    nat, _, _ = natural_equivalent(rng, pb)
    for problem in (pb, nat):
        for cost in (Cost("stress", 2), Cost("force", 1)):
            sol = StaticOptimization(cost).solve(problem)
            assert sol.status[2] == "infeasible"
            assert np.all(np.isnan(sol.sigma[2]))
            assert sol.residual[2] > 1e-3 * np.abs(problem.rhs[2]).max()
            assert np.sum(sol.optimal) == 5
    # the least-violation point is within the bounds and no other point does better
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    s = sol.sigma_least_violation[2]
    assert np.all(s >= 0) and np.all(s <= SIGMA_MAX)
    for _ in range(200):
        trial = np.clip(s + rng.normal(0, 0.02 * SIGMA_MAX, 5), 0, SIGMA_MAX)
        assert np.abs(pb.B[2] @ trial - tau[2]).max() >= sol.residual[2] * (1 - 1e-9)


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_reserve_lp_carries_exactly_the_deficit(form):
    pb = one_dof([10.0, CAP + 5.0, 20.0])
    cost = Cost("stress", 1)
    sol = StaticOptimization(cost, form=form, reserve=1e3).solve(pb)
    assert sol.ok, sol.summary()
    np.testing.assert_allclose(sol.reserve[:, 0], [0.0, 5.0, 0.0], atol=1e-8)
    np.testing.assert_allclose(sol.sigma[1], SIGMA_MAX, rtol=1e-9)
    assert sol.reserve_share[1, 0] == pytest.approx(5.0 / (CAP + 5.0), rel=1e-8)
    assert np.all(sol.residual < 1e-9)
    assert check_kkt(pb, cost, sol, tol=1e-7).all_ok


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
@pytest.mark.parametrize("cost", [Cost("stress", 2), Cost("stress", 3)], ids=str)
def test_reserve_quadratic(cost, form):
    pb = one_dof([10.0, CAP + 5.0, 20.0])
    sol = StaticOptimization(cost, form=form, reserve=1e4).solve(pb)
    assert sol.ok
    # frame 1: the muscles saturate and the reserve takes the rest
    assert sol.reserve[1, 0] == pytest.approx(5.0, rel=1e-6)
    # feasible frames: a quadratic penalty always lets the reserve carry a little
    assert np.all(sol.reserve_share[[0, 2]] < 1e-3)
    assert np.all(sol.residual < 1e-9 * CAP)
    assert check_kkt(pb, cost, sol, tol=1e-6).all_ok
    # a smaller weight lets the reserve carry more
    loose = StaticOptimization(cost, form=form, reserve=1.0).solve(pb)
    assert np.all(np.abs(loose.reserve[[0, 2]]) > np.abs(sol.reserve[[0, 2]]))


def test_reserve_natural_form():
    rng = np.random.default_rng(31)
    pb, _ = random_joint(rng, K=5, n=2, m=5)
    tau = pb.tau.copy()
    tau[1] *= 30.0
    pb = JointProblem(pb.B, tau, pb.pcsa, pb.sigma_min, pb.sigma_max)
    nat, _, _ = natural_equivalent(rng, pb, N=5)
    sol = StaticOptimization(Cost("stress", 2), reserve=1e3).solve(nat)
    assert sol.ok and sol.reserve.shape == (5, 5)
    assert np.abs(sol.reserve[1]).max() > 10 * np.abs(sol.reserve[[0, 2, 3, 4]]).max()
    assert check_kkt(nat, Cost("stress", 2), sol, tol=1e-6).all_ok
