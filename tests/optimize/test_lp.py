"""LP criteria (p = 1, min–max): scipy.linprog objective, recruitment, hand-derived answers."""

import numpy as np
import pytest
from scipy.optimize import linprog

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt

from ._problems import SIGMA_MAX, natural_equivalent, random_joint


def linprog_value(pb, k, c):
    """min c·u s.t. (B σ_max) u = τ, 0 ≤ u ≤ 1 (scipy's HiGHS, independent of CasADi)."""
    r = linprog(c, A_eq=pb.B[k] * SIGMA_MAX, b_eq=pb.tau[k], bounds=(0, 1), method="highs")
    assert r.status == 0
    return r.fun


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
@pytest.mark.parametrize("kind", ["stress", "force", "relative", "power"])
def test_p1_objective_equals_linprog(form, kind):
    rng = np.random.default_rng(10)
    pb, _ = random_joint(rng, K=12, n=2, m=6, velocity=True)
    cost = Cost(kind, 1)
    sol = StaticOptimization(cost, form=form).solve(pb)
    assert sol.ok, sol.summary()
    w = cost.weights(pb)
    for k in range(pb.n_frames):
        ref = linprog_value(pb, k, w[k] * SIGMA_MAX)
        assert sol.objective[k] == pytest.approx(ref, rel=1e-9, abs=1e-12 * w[k].sum() * 1e6)
    rep = check_kkt(pb, cost, sol, tol=1e-7)
    assert rep.all_ok, rep.summary()


def test_power_p1_uses_absolute_velocity():
    """Lengthening (v < 0) costs |F v|: with v = (−0.3, 0.1) and equal moment arms the
    muscle with the smaller |v| is recruited."""
    pb = JointProblem(B=[[[0.02 * 5e-4, 0.02 * 5e-4]]], tau=[[3.0]], pcsa=[5e-4, 5e-4],
                      sigma_min=0.0, sigma_max=1e6, velocity=[[-0.3, 0.1]])
    sol = StaticOptimization(Cost("power", 1)).solve(pb)
    np.testing.assert_allclose(sol.sigma, [[0.0, 3.0 / (0.02 * 5e-4)]], atol=1e-6)


def test_p1_recruits_largest_moment_arm_times_pcsa_first():
    """1 dof, p = 1 stress cost: min Σσ s.t. Σ c_j σ_j = τ is solved by loading muscles in
    decreasing order of c_j = r_j A_j (Dul et al., seed 004 §6.4); each one to σ_max before
    the next is recruited."""
    r = np.array([0.020, 0.035, 0.015, 0.030])
    A = np.array([6e-4, 5e-4, 9e-4, 2e-4])
    c = r * A  # 1.2e-5, 1.75e-5, 1.35e-5, 6e-6 → order 1, 2, 0, 3
    cap = c * SIGMA_MAX  # N·m each muscle can deliver
    taus = np.array([0.5 * cap[1], cap[1] + 0.5 * cap[2], cap[1] + cap[2] + 0.3 * cap[0]])
    pb = JointProblem(B=np.tile(c, (3, 1, 1)), tau=taus[:, None], pcsa=A, sigma_min=0.0,
                      sigma_max=SIGMA_MAX)
    sol = StaticOptimization(Cost("stress", 1)).solve(pb)
    expect = np.array([
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 1.0, 0.5, 0.0],
        [0.3, 1.0, 1.0, 0.0],
    ]) * SIGMA_MAX
    np.testing.assert_allclose(sol.sigma, expect, atol=1e-6 * SIGMA_MAX)
    # the force cost ranks by moment arm only (min ΣAσ = Σ F, torque r F): muscle 1 first
    solf = StaticOptimization(Cost("force", 1)).solve(pb.subset([0]))
    assert np.argmax(solf.sigma[0]) == np.argmax(r)


def test_minmax_two_muscles_equal_activation():
    """min max σ_j/σmax_j with Σ r_j A_j σ_j = τ: both muscles at the same activation
    t = τ / Σ r_j A_j σmax_j, whatever the moment arms."""
    r = np.array([0.02, 0.05])
    A = np.array([6e-4, 3e-4])
    smax = np.array([1e6, 0.6e6])
    tau = 7.0
    pb = JointProblem(B=[[r * A]], tau=[[tau]], pcsa=A, sigma_min=0.0, sigma_max=smax)
    for form in ("per_frame", "trajectory"):
        sol = StaticOptimization(Cost("minmax"), form=form).solve(pb)
        t = tau / np.sum(r * A * smax)
        np.testing.assert_allclose(sol.sigma[0] / smax, [t, t], rtol=1e-9)
        assert sol.objective[0] == pytest.approx(t, rel=1e-9)


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_minmax_objective_equals_linprog(form):
    rng = np.random.default_rng(11)
    pb, _ = random_joint(rng, K=10, n=2, m=6)
    sol = StaticOptimization(Cost("minmax"), form=form).solve(pb)
    assert sol.ok
    for k in range(pb.n_frames):  # variables [u, t]
        m = pb.n_muscles
        r = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.hstack([np.eye(m), -np.ones((m, 1))]),
                    b_ub=np.zeros(m), A_eq=np.hstack([pb.B[k] * SIGMA_MAX, np.zeros((2, 1))]),
                    b_eq=pb.tau[k], bounds=[(0, 1)] * m + [(None, None)], method="highs")
        assert sol.objective[k] == pytest.approx(r.fun, rel=1e-9)
    assert check_kkt(pb, Cost("minmax"), sol, tol=1e-7).all_ok


@pytest.mark.parametrize("cost", [Cost("stress", 1), Cost("minmax")])
def test_lp_per_frame_equals_trajectory_and_natural(cost):
    rng = np.random.default_rng(12)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    nat, _, _ = natural_equivalent(rng, pb)
    a = StaticOptimization(cost).solve(pb)
    b = StaticOptimization(cost, form="trajectory").solve(pb)
    c = StaticOptimization(cost).solve(nat)
    d = StaticOptimization(cost, form="trajectory").solve(nat)
    for s in (b, c, d):
        assert s.ok
        np.testing.assert_allclose(s.objective, a.objective, rtol=1e-8)
    if cost.kind != "minmax":  # a generic LP has a unique vertex; min–max only a unique t
        for s in (b, c, d):
            np.testing.assert_allclose(s.sigma / SIGMA_MAX, a.sigma / SIGMA_MAX, atol=1e-7)
