"""Problem validation and cost definitions (values, gradients, weights) by hand."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symbio.optimize import Cost, JointProblem, NaturalProblem, StaticOptimization


def small(**kw):
    args = dict(B=np.ones((3, 1, 2)), tau=np.ones((3, 1)), pcsa=[1e-4, 2e-4], sigma_min=0.0,
                sigma_max=1e6)
    args.update(kw)
    return JointProblem(**args)


def test_shapes_and_broadcasting():
    pb = small()
    assert (pb.n_frames, pb.n_rows, pb.n_muscles) == (3, 1, 2)
    assert pb.sigma_max.shape == (3, 2) and np.all(pb.sigma_max == 1e6)
    assert pb.muscle_names == ("m1", "m2")
    np.testing.assert_allclose(pb.force_max, [[100.0, 200.0]] * 3)
    one = JointProblem(B=[[1.0, 2.0]], tau=[3.0], pcsa=[1.0, 1.0], sigma_min=0, sigma_max=1)
    assert one.B.shape == (1, 1, 2) and one.tau.shape == (1, 1)


@pytest.mark.parametrize("kw, msg", [
    (dict(tau=np.ones((3, 2))), "tau"),
    (dict(pcsa=[1e-4]), "pcsa"),
    (dict(pcsa=[1e-4, -1.0]), "positive"),
    (dict(sigma_min=2e6), "sigma_min > sigma_max"),
    (dict(sigma_max=[1e6, 1e6, 1e6]), "sigma_max"),
    (dict(velocity=np.ones((2, 2))), "velocity"),
    (dict(muscle_names=["a"]), "muscle_names"),
    (dict(B=np.full((3, 1, 2), np.nan)), "finite"),
])
def test_validation(kw, msg):
    with pytest.raises(ValueError, match=msg):
        small(**kw)


def test_natural_validation():
    with pytest.raises(ValueError, match="C_hat"):
        NaturalProblem(np.ones((2, 3, 2)), np.ones((2, 1, 4)), np.ones((2, 3)), [1, 1], 0, 1)
    nat = NaturalProblem(np.ones((2, 3, 2)), np.ones((2, 1, 3)), np.ones((2, 3)), [1, 1], 0, 1)
    assert nat.n_multipliers == 1
    # residual sign convention: B̂σ − Ĉᵀλ̂ − b
    r = nat.residual(np.ones((2, 2)), lambda_hat=np.ones((2, 1)))
    np.testing.assert_allclose(r, np.full((2, 3), 2.0 - 1.0 - 1.0))


def test_cost_validation():
    with pytest.raises(ValueError):
        Cost("energy")
    with pytest.raises(ValueError):
        Cost("stress", 0.5)
    with pytest.raises(ValueError, match="velocity"):
        StaticOptimization(Cost("power", 2)).solve(small())
    with pytest.raises(ValueError, match="sigma_min >= 0"):
        StaticOptimization(Cost("stress", 3)).solve(small(sigma_min=-1e5))
    # even p accepts negative lower bounds
    StaticOptimization(Cost("stress", 2)).solve(small(sigma_min=-1e5))


def test_cost_values_by_hand():
    pcsa = np.array([1e-4, 3e-4])
    v = np.array([[0.1, -0.2]])
    pb = JointProblem(B=[[[1.0, 1.0]]], tau=[[0.0]], pcsa=pcsa, sigma_min=0.0,
                      sigma_max=[1e6, 2e6], velocity=v)
    sig = np.array([[2e5, 5e5]])
    # F = A σ = (20 N, 150 N)
    assert Cost("stress", 2).value(pb, sig)[0] == pytest.approx(2e5**2 + 5e5**2)
    assert Cost("force", 3).value(pb, sig)[0] == pytest.approx(20.0**3 + 150.0**3)
    # |F v|^p: lengthening muscle counts positively
    assert Cost("power", 1).value(pb, sig)[0] == pytest.approx(20 * 0.1 + 150 * 0.2)
    assert Cost("power", 2).value(pb, sig)[0] == pytest.approx(2.0**2 + 30.0**2)
    assert Cost("relative", 2).value(pb, sig)[0] == pytest.approx(0.2**2 + 0.25**2)
    assert Cost("minmax").value(pb, sig)[0] == pytest.approx(0.25)


@settings(max_examples=25, deadline=None)
@given(p=st.floats(1.2, 4.0), kind=st.sampled_from(["stress", "force", "power", "relative"]),
       seed=st.integers(0, 10_000))
def test_gradient_matches_finite_differences(p, kind, seed):
    rng = np.random.default_rng(seed)
    m = 4
    pb = JointProblem(B=rng.normal(size=(1, 2, m)), tau=[[0.0, 0.0]],
                      pcsa=rng.uniform(1e-4, 1e-3, m), sigma_min=0.0, sigma_max=1e6,
                      velocity=rng.normal(size=(1, m)))
    c = Cost(kind, p)
    sig = rng.uniform(1e5, 9e5, size=(1, m))
    g = c.gradient(pb, sig)[0]
    h = 1.0
    total = abs(c.value(pb, sig)[0])
    for j in range(m):
        e = np.zeros((1, m))
        e[0, j] = h
        fd = (c.value(pb, sig + e)[0] - c.value(pb, sig - e)[0]) / (2 * h)
        # the difference of two totals loses ~1e-16·J/h to rounding (a muscle whose term
        # is tiny next to the others' is dominated by it): allow for that, not more
        assert g[j] == pytest.approx(fd, rel=1e-5, abs=1e-9 * total / h)
