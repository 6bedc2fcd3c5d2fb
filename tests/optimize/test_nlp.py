"""Other p (IPOPT): closed forms, per-frame == trajectory, natural == joint, KKT."""

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt
from symbio.optimize._standard import standardize

from ._problems import SIGMA_MAX, natural_equivalent, random_joint


@pytest.mark.parametrize("p", [3.0, 1.5, 4.0])
def test_one_dof_closed_form(p):
    """min Σσ_j^p s.t. Σ c_j σ_j = τ, no bound active: p σ_j^(p−1) = ν c_j, so
    σ_j ∝ c_j^(1/(p−1)); scale to satisfy the equation."""
    c = np.array([1.2e-5, 0.6e-5, 2.0e-5])
    tau = 10.0
    pb = JointProblem(B=[[c]], tau=[[tau]], pcsa=[5e-4] * 3, sigma_min=0.0, sigma_max=1e6)
    e = c ** (1.0 / (p - 1.0))
    expect = tau * e / np.dot(c, e)
    for form in ("per_frame", "trajectory"):
        sol = StaticOptimization(Cost("stress", p), form=form).solve(pb)
        np.testing.assert_allclose(sol.sigma[0], expect, rtol=1e-7)
        assert sol.iterations[0] > 0 or form == "trajectory"


@pytest.mark.parametrize("p", [1.0, 2.0, 3.0])
def test_per_frame_equals_trajectory(p):
    rng = np.random.default_rng(20)
    pb, _ = random_joint(rng, K=15, n=2, m=6)
    cost = Cost("stress", p)
    a = StaticOptimization(cost, form="per_frame").solve(pb)
    b = StaticOptimization(cost, form="trajectory").solve(pb)
    assert a.ok and b.ok
    # p = 3: a muscle near σ = 0 has almost no curvature (J ~ σ³), so σ itself is only
    # determined to ~√tol there; objective and KKT are tight
    atol = 1e-5 if p == 3.0 else 1e-7
    np.testing.assert_allclose(a.sigma / SIGMA_MAX, b.sigma / SIGMA_MAX, atol=atol)
    np.testing.assert_allclose(a.objective, b.objective, rtol=1e-8)
    for s in (a, b):
        rep = check_kkt(pb, cost, s, tol=1e-6)
        assert rep.all_ok, rep.summary()


def test_p3_natural_equals_joint():
    rng = np.random.default_rng(21)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    nat, X, y = natural_equivalent(rng, pb, N=6)
    cost = Cost("force", 3)
    sj = StaticOptimization(cost).solve(pb)
    sn = StaticOptimization(cost).solve(nat)
    tn = StaticOptimization(cost, form="trajectory").solve(nat)
    for s in (sn, tn):
        assert s.ok
        np.testing.assert_allclose(s.sigma / SIGMA_MAX, sj.sigma / SIGMA_MAX, atol=1e-5)
        # nearly idle frames have tiny J ~ σ³: compare against the trajectory's scale
        np.testing.assert_allclose(s.objective, sj.objective, rtol=1e-8,
                                   atol=1e-8 * sj.objective.max())
        assert check_kkt(nat, cost, s, tol=1e-6).all_ok


def test_sqpmethod_and_warm_start_agree_with_ipopt():
    rng = np.random.default_rng(22)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    cost = Cost("relative", 3)
    ref = StaticOptimization(cost, form="trajectory").solve(pb)
    for kw in (dict(warm_start=False), dict(warm_start=True), dict(solver="sqpmethod")):
        s = StaticOptimization(cost, **kw).solve(pb)
        assert s.ok
        np.testing.assert_allclose(s.objective, ref.objective, rtol=1e-8)
        assert check_kkt(pb, cost, s, tol=1e-6).all_ok


def test_bounds_hold_exactly():
    """IPOPT with bound_relax_factor = 0: no σ outside [σ_min, σ_max], not even by 1e-8."""
    rng = np.random.default_rng(23)
    pb, _ = random_joint(rng, K=10, n=2, m=5, sigma_min=1e4)
    sol = StaticOptimization(Cost("stress", 3)).solve(pb)
    assert sol.ok
    # what IPOPT returned, before the bounds are enforced on the output
    np.testing.assert_array_equal(sol.info["bound_violation"], np.zeros(10))


def test_bound_violation_reports_what_was_clipped():
    """The report can fail: a solver iterate outside a bound is measured, not hidden."""
    rng = np.random.default_rng(23)
    pb, _ = random_joint(rng, K=4, n=2, m=5, sigma_min=1e4)
    opt = StaticOptimization(Cost("stress", 3))
    std = standardize(pb, opt.cost, None)
    z = np.zeros((4, std.nz))
    z[:, :5] = pb.sigma_min / std.s
    z[1, 0] = (pb.sigma_min[1, 0] - 5.0) / std.s[0]  # 5 Pa below the lower bound
    status = np.array(["optimal"] * 4, dtype=object)
    info: dict = {}
    sol = opt._assemble(pb, std, z, np.zeros((4, std.m + std.L)), status, np.zeros(4, int),
                        "test", info, 0.0)
    np.testing.assert_allclose(info["bound_violation"], [0.0, 5.0, 0.0, 0.0], atol=1e-9)
    assert sol.sigma[1, 0] == pb.sigma_min[1, 0]
