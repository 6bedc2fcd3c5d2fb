"""Solution fields, explicit solver choices, polish certification, progress output."""

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt
from symbio.optimize import backends as bk
from symbio.optimize._standard import standardize
from tests.optimize.synthetic_arm import flexion_task, natural_from_joint

from ._problems import SIGMA_MAX, random_joint


def test_solution_fields():
    rng = np.random.default_rng(60)
    pb, _ = random_joint(rng, K=7, n=2, m=5)
    pb = JointProblem(pb.B, pb.tau, pb.pcsa, pb.sigma_min, pb.sigma_max,
                      muscle_names=list("abcde"), time=np.linspace(0, 1, 7))
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    assert sol.sigma.shape == sol.force.shape == (7, 5)
    np.testing.assert_allclose(sol.force, sol.sigma * pb.pcsa)
    assert sol.lambda_hat is None and sol.reserve is None
    assert sol.status.shape == (7,) and sol.ok
    assert sol.muscle_names == tuple("abcde") and sol.time[-1] == 1.0
    assert sol.iterations.shape == (7,) and sol.wall_time > 0
    np.testing.assert_allclose(sol.objective, np.sum(sol.sigma**2, axis=1), rtol=1e-12)
    assert np.all(sol.residual <= 1e-12 * np.abs(pb.tau).max())
    assert "7/7 optimal" in sol.summary()
    np.testing.assert_allclose(sol.activation(pb.sigma_max), sol.sigma / SIGMA_MAX)


@pytest.mark.parametrize("solver", ["ipqp", "proxqp", "ipopt", "highs"])
def test_trajectory_solvers_agree(solver):
    rng = np.random.default_rng(61)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    ref = StaticOptimization(Cost("force", 2)).solve(pb)
    sol = StaticOptimization(Cost("force", 2), form="trajectory", solver=solver).solve(pb)
    assert sol.ok and sol.solver.startswith(solver)
    atol = 1e-5 if solver in ("ipopt", "highs") else 1e-8
    np.testing.assert_allclose(sol.sigma / SIGMA_MAX, ref.sigma / SIGMA_MAX, atol=atol)


def test_polish_certifies_or_rejects():
    rng = np.random.default_rng(62)
    pb, _ = random_joint(rng, K=10, n=2, m=5)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    data = bk.qp_data(standardize(pb, Cost("stress", 2), None))
    z_opt = sol.sigma / SIGMA_MAX
    # multipliers consistent with the optimum's active set → certified, exact
    lam = np.where(sol.at_lower, -1.0, np.where(sol.at_upper, 1.0, 0.0))
    z, ok = bk.polish(data, z_opt, lam, 1e-10)
    assert ok.all()
    np.testing.assert_allclose(z, z_opt, atol=1e-12)
    # claiming no active bound: the equality-constrained point leaves the box → rejected
    z, ok = bk.polish(data, z_opt, np.zeros_like(lam), 1e-10)
    has_active = sol.at_lower.any(axis=1) | sol.at_upper.any(axis=1)
    assert not np.any(ok[has_active]) and np.all(ok[~has_active])


def test_invalid_choices():
    with pytest.raises(ValueError):
        StaticOptimization(Cost(), form="batch")
    with pytest.raises(ValueError):
        StaticOptimization(Cost(), solver="gurobi")
    with pytest.raises(ValueError):
        StaticOptimization(Cost(), reserve=-1.0)
    pb, _ = random_joint(np.random.default_rng(0), K=2)
    with pytest.raises(ValueError, match="LP"):
        StaticOptimization(Cost("stress", 1), solver="daqp").solve(pb)
    with pytest.raises(ValueError, match="NLP"):
        StaticOptimization(Cost("stress", 3), solver="qpoases").solve(pb)
    nat = natural_from_joint(flexion_task(5), N=5)
    with pytest.raises(ValueError, match="daqp"):
        StaticOptimization(Cost("stress", 2), solver="daqp").solve(nat)


def test_progress_is_silent_without_a_terminal(capsys):
    """progress=True draws a bar on a terminal only (tests/test_progress.py runs one);
    captured output, as in logs and pipes, stays empty."""
    pb, _ = random_joint(np.random.default_rng(1), K=3)
    sol = StaticOptimization(Cost("stress", 3), progress=True).solve(pb)
    out = capsys.readouterr()
    assert out.err == "" and out.out == "" and (sol.status == "optimal").all()


def test_warm_start_saves_ipopt_iterations():
    pb = flexion_task(40)
    cold = StaticOptimization(Cost("stress", 3), solver="ipopt", warm_start=False).solve(pb)
    warm = StaticOptimization(Cost("stress", 3), solver="ipopt", warm_start=True).solve(pb)
    assert cold.ok and warm.ok
    assert warm.iterations.sum() < cold.iterations.sum()
    np.testing.assert_allclose(warm.objective, cold.objective, rtol=1e-8)


def test_synthetic_task_is_feasible_and_consistent():
    pb = flexion_task(30)
    nat = natural_from_joint(pb)
    cost = Cost("stress", 2)
    a = StaticOptimization(cost).solve(pb)
    b = StaticOptimization(cost).solve(nat)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.sigma / SIGMA_MAX, b.sigma / SIGMA_MAX, atol=1e-8)
    assert check_kkt(nat, cost, b).all_ok


def test_failed_frames_are_flagged_not_returned(monkeypatch):
    """If every solver returns garbage on a feasible frame, the frame is "failed" (NaN)."""
    rng = np.random.default_rng(63)
    pb, _ = random_joint(rng, K=4, n=2, m=5)
    real_frames, real_one = bk.conic_frames, bk.conic_one
    real_active = bk.active_set

    def broken_active(data, tol, *args, **kwargs):
        z, ok, its, engines = real_active(data, tol, *args, **kwargs)
        z = z.copy()
        z[2] = 0.5  # wrong (does not satisfy the equations), and claimed certified
        return z, ok, its, engines

    def broken_frames(plugin, data, tol):
        x, ok = real_frames(plugin, data, tol)
        if plugin == "daqp":
            x = x.copy()
            x[2] = 0.5  # wrong (does not satisfy the equations)
        return x, ok

    def broken_one(plugin, data, k, tol, fresh=False):
        x, ok, it = real_one(plugin, data, k, tol, fresh)
        return (x * 0.5, ok, it) if plugin == "qpoases" else (x, ok, it)

    def broken_nlp(plugin, data, tol, warm_start, progress=None, frames=None):
        K, nz = data.A.shape[0], data.A.shape[2]
        return np.full((K, nz), np.nan), np.zeros(K, bool), np.full(K, 3)

    monkeypatch.setattr(bk, "active_set", broken_active)
    monkeypatch.setattr(bk, "conic_frames", broken_frames)
    monkeypatch.setattr(bk, "conic_one", broken_one)
    monkeypatch.setattr(bk, "nlp_frames", broken_nlp)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    assert sol.status.tolist() == ["optimal", "optimal", "failed", "optimal"]
    assert np.all(np.isnan(sol.sigma[2])) and np.isnan(sol.objective[2])
    assert sol.failed_frames.tolist() == [2] and not sol.ok
