"""The C active set (symbio/optimize/backends/active_set.c): against the exhaustive
active-set reference and the NumPy version; what it leaves to NumPy; no compiler."""

import numpy as np
import pytest

from symbio.kernels import native
from symbio.optimize import Cost, StaticOptimization, check_kkt
from symbio.optimize import backends as bk
from symbio.optimize._standard import standardize
from symbio.optimize.backends import _native
from symbio.optimize.backends import c_active_set as cas
from symbio.optimize.backends.conic import ConicData

from ._problems import SIGMA_MAX, brute_force_qp, natural_equivalent, random_joint
from .synthetic_arm import flexion_task, natural_from_joint

pytestmark = pytest.mark.skipif(cas.unavailable() is not None,
                                reason=f"no C active set: {cas.unavailable()}")


def _data(pb, reserve=None, kind="stress"):
    std = standardize(pb, Cost(kind, 2), reserve)
    return std, bk.qp_data(std)


@pytest.mark.parametrize("kind", ["stress", "force"])
def test_equals_the_exhaustive_reference(kind):
    rng = np.random.default_rng(11)
    pb, _ = random_joint(rng, K=40, n=2, m=5)
    std, data = _data(pb, kind=kind)
    z, ok, its = cas.c_active_set(data, 1e-10)
    assert ok.sum() >= 36  # nearly every frame certified by C itself
    w = Cost(kind, 2).weights(pb)
    for k in np.flatnonzero(ok):
        ref = brute_force_qp(pb.B[k], pb.tau[k], w[k] ** 2, pb.sigma_min[k], pb.sigma_max[k])
        np.testing.assert_allclose(z[k] * std.s / SIGMA_MAX, ref / SIGMA_MAX, atol=1e-9)
    at_bound = (z <= data.lbx + 1e-12) | (z >= data.ubx - 1e-12)
    assert at_bound[ok].any(axis=1).sum() >= 10  # frames with active bounds are compared
    assert its[ok].min() >= 1 and its[ok].max() <= 40


def test_natural_form_gives_the_joint_forms_muscle_stresses():
    """h = 0 on λ̃ (the bordered system): the natural equivalent of a joint problem has the
    same σ, and λ̂ = Xσ − y (natural_equivalent's construction)."""
    rng = np.random.default_rng(12)
    pb, _ = random_joint(rng, K=30, n=2, m=5)
    nat, X, y = natural_equivalent(rng, pb, N=6)
    sj, dj = _data(pb)
    sn, dn = _data(nat)
    zj, okj, _ = cas.c_active_set(dj, 1e-10)
    zn, okn, _ = cas.c_active_set(dn, 1e-10)
    both = okj & okn
    assert both.sum() >= 27
    sig_j, sig_n = zj[:, :5] * sj.s, zn[:, :5] * sn.s
    np.testing.assert_allclose(sig_n[both] / SIGMA_MAX, sig_j[both] / SIGMA_MAX, atol=1e-9)
    lam = zn[:, 5:] / sn.gam
    expect = np.einsum("klm,km->kl", X, sig_n) - y
    np.testing.assert_allclose(lam[both], expect[both], rtol=1e-7,
                               atol=1e-9 * np.abs(expect[both]).max())


@pytest.mark.parametrize("reserve", [None, 1.0])
def test_agrees_with_the_numpy_version(reserve):
    rng = np.random.default_rng(13)
    pb, _ = random_joint(rng, K=300, n=4, m=12)
    for prob in (pb, natural_equivalent(rng, pb, N=7)[0]):
        _, data = _data(prob, reserve)
        zc, okc, _ = cas.c_active_set(data, 1e-10)
        zn, okn, _ = bk.active_set_trajectory(data, 1e-10)
        both = okc & okn
        assert both.sum() >= 270
        np.testing.assert_allclose(zc[both], zn[both], atol=1e-7)


def test_started_at_the_optimal_set_it_takes_one_iteration():
    pb = flexion_task(100)
    for prob in (pb, natural_from_joint(pb)):
        _, data = _data(prob)
        z, ok, its = cas.c_active_set(data, 1e-10)
        assert ok.all() and its.max() >= 2
        lo = np.isfinite(data.lbx) & (z <= data.lbx)
        hi = np.isfinite(data.ubx) & (z >= data.ubx) & ~lo
        z1, ok1, its1 = cas.c_active_set(data, 1e-10, start=(lo, hi))
        assert ok1.all() and its1.max() == 1
        np.testing.assert_allclose(z1, z, atol=1e-12)


def _two_rows_one_muscle_free() -> ConicData:
    """Two rows, three variables; the optimum has two at their upper bound and one free:
    with that set the Schur complement (2 × 2 from one free column) is singular."""
    A = np.array([[[1.0, 1.0, 1.0], [0.0, 1.0, 1.0]]])
    return ConicData(h=np.full((1, 3), 2.0), g=np.zeros((1, 3)), A=A,
                     lba=np.array([[2.5, 2.0]]), uba=np.array([[2.5, 2.0]]),
                     lbx=np.zeros((1, 3)), ubx=np.ones((1, 3)))


def test_a_singular_system_is_left_to_numpy_which_solves_it():
    data = _two_rows_one_muscle_free()
    start = (np.zeros((1, 3), bool), np.array([[False, True, True]]))
    z, ok, _ = cas.c_active_set(data, 1e-10, start=start)
    assert not ok[0]  # C does not guess: one free variable for two rows
    z, ok, its, engines = bk.active_set(data, 1e-10)
    assert ok[0]
    np.testing.assert_allclose(z[0], [0.5, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(data.A[0] @ z[0], data.lba[0], atol=1e-12)


def test_static_optimization_says_which_engine_solved():
    pb = flexion_task(50)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    assert sol.ok and sol.solver == "active-set"
    assert sol.info["active_set_frames"] == {"c": 50, "numpy": 0}
    assert sol.iterations.min() >= 1  # C reports its iterations per frame
    assert check_kkt(pb, Cost("stress", 2), sol).all_ok


def test_without_a_compiler_numpy_solves_the_same(monkeypatch):
    pb = flexion_task(40)
    with_c = StaticOptimization(Cost("stress", 2)).solve(pb)

    def no_compiler():
        raise native.NativeBuildError("no C compiler found (set CC, or install gcc)")

    monkeypatch.setattr(native, "_compiler", no_compiler)
    _native.forget()
    try:
        assert "no C compiler" in cas.unavailable()
        sol = StaticOptimization(Cost("stress", 2)).solve(pb)
        lp = StaticOptimization(Cost("stress", 1)).solve(pb)
    finally:
        monkeypatch.undo()
        _native.forget()
    assert sol.ok and sol.info["active_set_frames"] == {"c": 0, "numpy": 40}
    np.testing.assert_allclose(sol.sigma, with_c.sigma, rtol=0, atol=1e-9 * SIGMA_MAX)
    assert lp.ok and lp.solver == "highs"  # the LPs by HiGHS


def test_bad_data_is_refused_or_left_unsolved():
    data = _two_rows_one_muscle_free()
    lp = ConicData(None, data.g, data.A, data.lba, data.uba, data.lbx, data.ubx)
    with pytest.raises(ValueError, match="data.h"):
        cas.c_active_set(lp, 1e-10)  # an LP's layout (found in review: a segfault)
    wrong = ConicData(data.h[:, :2], data.g, data.A, data.lba, data.uba, data.lbx, data.ubx)
    with pytest.raises(ValueError, match="h must have shape"):
        cas.c_active_set(wrong, 1e-10)
    nan = ConicData(np.array([[np.nan, 2.0, 2.0]]), data.g, data.A, data.lba, data.uba,
                    data.lbx, data.ubx)
    z, ok, _ = cas.c_active_set(nan, 1e-10)
    assert not ok[0] and np.isnan(z).all()
