"""The C simplex (symbio/optimize/backends/simplex.c): against SciPy's linprog, on
infeasible, unbounded and degenerate LPs, and as StaticOptimization's LP solver."""

import numpy as np
import pytest
from scipy.optimize import linprog

from symbio.optimize import Cost, JointProblem, StaticOptimization, check_kkt
from symbio.optimize import backends as bk
from symbio.optimize._standard import standardize
from symbio.optimize.backends import c_simplex as cs
from symbio.optimize.backends.conic import ConicData

from ._problems import natural_equivalent, random_joint
from .synthetic_arm import flexion_task

pytestmark = pytest.mark.skipif(cs.unavailable() is not None,
                                reason=f"no C simplex: {cs.unavailable()}")


def _linprog(data: ConicData, k: int):
    """The same LP by SciPy's HiGHS (independent of the C code and of CasADi)."""
    eq = data.lba[k] == data.uba[k]
    A = data.A[k]
    kw = {}
    if (~eq).any():
        rows = np.flatnonzero(~eq)
        kw = {"A_ub": np.vstack([A[rows], -A[rows]]),
              "b_ub": np.concatenate([np.where(np.isfinite(data.uba[k, rows]), data.uba[k, rows],
                                               1e300),
                                      np.where(np.isfinite(data.lba[k, rows]),
                                               -data.lba[k, rows], 1e300)])}
    bounds = [(None if not np.isfinite(lo) else lo, None if not np.isfinite(hi) else hi)
              for lo, hi in zip(data.lbx[k], data.ubx[k], strict=True)]
    r = linprog(data.g[k], A_eq=A[eq], b_eq=data.lba[k, eq], bounds=bounds, method="highs", **kw)
    return r


@pytest.mark.parametrize("cost", [Cost("stress", 1), Cost("force", 1), Cost("minmax")])
@pytest.mark.parametrize("natural", [False, True])
@pytest.mark.parametrize("reserve", [None, 1.0])
def test_objective_equals_linprogs(cost, natural, reserve):
    rng = np.random.default_rng(31)
    pb, _ = random_joint(rng, K=25, n=3, m=8)
    if natural:
        pb = natural_equivalent(rng, pb, N=6)[0]
    data = bk.lp_data(standardize(pb, cost, reserve))
    x, status, its = cs.c_simplex(data, 1e-10)
    assert np.all(status == cs.OPTIMAL)
    for k in range(pb.n_frames):
        ref = _linprog(data, k)
        assert ref.status == 0
        got = float(data.g[k] @ x[k])
        assert got == pytest.approx(ref.fun, rel=1e-9, abs=1e-12)
        np.testing.assert_allclose(data.A[k] @ x[k], np.clip(data.A[k] @ x[k], data.lba[k],
                                                            data.uba[k]), atol=1e-12)
        eq = data.lba[k] == data.uba[k]
        np.testing.assert_allclose((data.A[k] @ x[k])[eq], data.lba[k, eq], atol=1e-12)
        assert np.all(x[k] >= data.lbx[k] - 1e-12) and np.all(x[k] <= data.ubx[k] + 1e-12)


def test_infeasible_and_unbounded_are_said():
    # z1 + z2 = 3 with 0 <= z <= 1: infeasible; min -z2 with z2 free: unbounded
    A = np.array([[[1.0, 1.0]], [[1.0, -1.0]]])
    data = ConicData(h=None, g=np.array([[1.0, 1.0], [0.0, -1.0]]), A=A,
                     lba=np.array([[3.0], [0.0]]), uba=np.array([[3.0], [0.0]]),
                     lbx=np.array([[0.0, 0.0], [-np.inf, -np.inf]]),
                     ubx=np.array([[1.0, 1.0], [np.inf, np.inf]]))
    _, status, _ = cs.c_simplex(data, 1e-10)
    assert status.tolist() == [cs.INFEASIBLE, cs.UNBOUNDED]


def test_a_degenerate_lp_terminates_at_its_optimum():
    """Min–max over 12 identical muscles: every vertex is degenerate (ties in every ratio
    test); Bland's rule ends the cycling at the optimum t = τ / (12 r σ_max)."""
    m = 12
    pb = JointProblem(B=np.full((1, 1, m), 0.01 * 1e-4), tau=[[6.0]], pcsa=np.full(m, 1e-4),
                      sigma_min=0.0, sigma_max=1e6)
    sol = StaticOptimization(Cost("minmax")).solve(pb)
    assert sol.ok and sol.solver == "simplex"
    assert sol.info["simplex_frames"] == {"optimal": 1, "infeasible": 0, "left": 0}
    assert np.max(sol.sigma) / 1e6 == pytest.approx(6.0 / (m * 0.01 * 1e-4 * 1e6), rel=1e-12)


def test_static_optimization_solves_the_lps_in_c():
    pb = flexion_task(60)
    for cost in (Cost("stress", 1), Cost("minmax")):
        sol = StaticOptimization(cost).solve(pb)
        assert sol.ok and sol.solver == "simplex"
        assert sol.info["simplex_frames"]["optimal"] == 60
        rep = check_kkt(pb, cost, sol, tol=1e-7)
        assert rep.all_ok, rep.summary()
        ref = StaticOptimization(cost, solver="highs").solve(pb)
        np.testing.assert_allclose(sol.objective, ref.objective, rtol=1e-9)


def test_infeasible_frames_are_reported_infeasible():
    """An elbow torque no muscle can give (all moment arms one sign, τ the other)."""
    pb = JointProblem(B=[[[0.02e-4, 0.03e-4]], [[0.02e-4, 0.03e-4]]], tau=[[3.0], [-3.0]],
                      pcsa=[1e-4, 1e-4], sigma_min=0.0, sigma_max=1e6)
    sol = StaticOptimization(Cost("stress", 1)).solve(pb)
    assert sol.status.tolist() == ["optimal", "infeasible"]
    assert sol.info["simplex_frames"] == {"optimal": 1, "infeasible": 1, "left": 0}


def test_a_row_that_is_an_inequality_in_one_frame_and_an_equality_in_another():
    """Frame 0: 0 ≤ z1 + z2 ≤ 2; frame 1: z1 + z2 = 1 (found in review: frame 1 solved
    z1 + z2 = 2 and said optimal)."""
    data = ConicData(h=None, g=np.array([[-1.0, -1.0], [1.0, 2.0]]),
                     A=np.array([[[1.0, 1.0]], [[1.0, 1.0]]]), lba=np.array([[0.0], [1.0]]),
                     uba=np.array([[2.0], [1.0]]), lbx=np.zeros((2, 2)),
                     ubx=np.full((2, 2), 5.0))
    x, status, _ = cs.c_simplex(data, 1e-10)
    assert status.tolist() == [cs.OPTIMAL, cs.OPTIMAL]
    assert x[0].sum() == pytest.approx(2.0) and x[1].tolist() == pytest.approx([1.0, 0.0])


def test_non_finite_data_is_not_certified():
    A = np.array([[[1.0, 1.0]]] * 3)
    A[2, 0, 1] = np.nan
    data = ConicData(h=None, g=np.array([[np.nan, 1.0], [1.0, 1.0], [1.0, 1.0]]), A=A,
                     lba=np.ones((3, 1)), uba=np.ones((3, 1)), lbx=np.zeros((3, 2)),
                     ubx=np.ones((3, 2)))
    _, status, _ = cs.c_simplex(data, 1e-10)
    assert status.tolist() == [0, cs.OPTIMAL, 0]


def test_tiny_rows_are_judged_relative_to_their_scale():
    """A and b of order 1e-11 and infeasible (z ≤ 1 cannot reach b): infeasible, not z = 0
    certified with a residual the size of b (found in review)."""
    data = ConicData(h=None, g=np.array([[1.0, 1.0]]), A=np.array([[[1e-11, 1e-11]]]),
                     lba=np.array([[3e-11]]), uba=np.array([[3e-11]]), lbx=np.zeros((1, 2)),
                     ubx=np.ones((1, 2)))
    _, status, _ = cs.c_simplex(data, 1e-10)
    assert status.tolist() == [cs.INFEASIBLE]
