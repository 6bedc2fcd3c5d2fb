"""The NumPy not-a-knot spline (``symbio.motion.spline``) is scipy's ``CubicSpline``, bit for
bit: values and derivatives 0–3, at and between the knots and beyond the ends, uniform and
uneven knots, one to many columns; and ``spline_fit`` uses scipy for other conditions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from symbio.motion import spline_fit
from symbio.motion.spline import NotAKnotSpline


@pytest.mark.parametrize("n", [4, 5, 6, 7, 10, 90, 359, 1436])
@pytest.mark.parametrize("m", [1, 2, 9])
def test_equals_scipy_bit_for_bit(n, m):
    rng = np.random.default_rng(n * 100 + m)
    for uneven in (False, True):
        x = np.sort(rng.uniform(0, 3, n)) if uneven else np.linspace(0, 1.79, n)
        y = rng.normal(size=(n, m)) * 10 ** rng.uniform(-3, 3)
        ref, ours = CubicSpline(x, y, axis=0), NotAKnotSpline(x, y)
        xp = np.concatenate([x, np.linspace(x[0] - 0.1, x[-1] + 0.1, 3 * n)])
        for nu in range(4):
            np.testing.assert_array_equal(ours(xp, nu), ref(xp, nu))


def test_shapes_follow_scipy():
    x = np.linspace(0, 1, 12)
    y1, y3 = np.sin(x), np.column_stack([x, x**2, np.cos(x)])
    for y in (y1, y3):
        ref, ours = CubicSpline(x, y), NotAKnotSpline(x, y)
        for xp in (0.3, np.array([0.1, 0.5]), np.array([[0.1, 0.2], [0.3, 0.4]])):
            assert ours(xp).shape == ref(xp).shape
            np.testing.assert_array_equal(ours(xp, 2), ref(xp, 2))


def test_a_cubic_is_reproduced():
    x = np.linspace(-1, 2, 9)
    s = NotAKnotSpline(x, 2 * x**3 - x + 1)
    xp = np.linspace(-1, 2, 31)
    np.testing.assert_allclose(s(xp), 2 * xp**3 - xp + 1, atol=1e-12)
    np.testing.assert_allclose(s(xp, 2), 12 * xp, atol=1e-10)


def test_bad_input():
    with pytest.raises(ValueError, match="n >= 4"):
        NotAKnotSpline(np.arange(3.0), np.arange(3.0))
    with pytest.raises(ValueError, match="increasing"):
        NotAKnotSpline(np.array([0.0, 1, 1, 2]), np.zeros(4))
    with pytest.raises(ValueError, match="nu"):
        NotAKnotSpline(np.arange(5.0), np.arange(5.0))(1.0, 4)


def test_spline_fit_uses_scipy_for_other_conditions():
    t = np.linspace(0, 1, 20)
    y = np.column_stack([np.sin(3 * t), t**2])
    assert isinstance(spline_fit(t, y), NotAKnotSpline)
    natural = spline_fit(t, y, resample=1, bc_type="natural")
    assert isinstance(natural, CubicSpline)
    np.testing.assert_array_equal(natural(t[3:7]), CubicSpline(t, y, bc_type="natural")(t[3:7]))
    twice = spline_fit(t, y, resample=4)
    t2 = np.linspace(0, 1, 80)
    ref = CubicSpline(t2, CubicSpline(t, y)(t2))
    np.testing.assert_array_equal(twice(t2, 1), ref(t2, 1))


@pytest.mark.parametrize("n", [90, 1436])
@pytest.mark.parametrize("m", [1, 2, 9])
def test_long_splines_by_lapack_equal_scipy_bit_for_bit(n, m, monkeypatch):
    """From LAPACK_FROM_KNOTS knots the slopes are solved by LAPACK's dgtsv itself (here
    from 4 knots, to test it on small systems): still scipy's spline, bit for bit."""
    from symbio.motion import spline as spline_mod

    monkeypatch.setattr(spline_mod, "LAPACK_FROM_KNOTS", 4)
    rng = np.random.default_rng(n + m)
    x = np.sort(rng.uniform(0, 3, n))
    y = rng.normal(size=(n, m))
    ref, ours = CubicSpline(x, y, axis=0), NotAKnotSpline(x, y)
    for nu in range(4):
        np.testing.assert_array_equal(ours(x, nu), ref(x, nu))


@pytest.mark.parametrize("n, m", [(6, 1), (40, 3), (301, 10)])
def test_natural_quintic_equals_scipys(n, m):
    """The NumPy natural quintic spline (OpenSim's GCVSpline(5) without smoothing) against
    scipy's make_interp_spline with the same end conditions, on uneven knots, inside and
    a little beyond them."""
    from scipy.interpolate import make_interp_spline

    from symbio.motion.spline import natural_quintic_spline

    rng = np.random.default_rng(n)
    x = np.cumsum(rng.uniform(0.8, 1.2, n)) * 0.01  # steps within the dense solve's ratio
    y = np.cumsum(rng.normal(size=(n, m)), axis=0)
    z = np.zeros(m)
    ref = make_interp_spline(x, y, k=5, bc_type=([(3, z), (4, z)], [(3, z), (4, z)]), axis=0)
    mine = natural_quintic_spline(x, y)
    xp = np.linspace(x[0] - 0.005, x[-1] + 0.005, 997)
    for nu in (0, 1, 2, 3):
        scale = np.max(np.abs(ref(xp, nu)))
        assert np.max(np.abs(mine(xp, nu) - ref(xp, nu))) < 1e-10 * scale, nu


def test_natural_cubic_equals_scipys():
    from scipy.interpolate import CubicSpline

    from symbio.motion.spline import natural_cubic_spline

    rng = np.random.default_rng(2)
    x = np.cumsum(rng.uniform(0.5, 1.5, 500))
    y = rng.normal(size=(500, 4))
    ref = CubicSpline(x, y, bc_type="natural")
    xp = np.linspace(x[0] - 1, x[-1] + 1, 3001)
    for nu in (0, 1, 2):
        np.testing.assert_allclose(natural_cubic_spline(x, y)(xp, nu), ref(xp, nu),
                                   rtol=0, atol=1e-12 * np.max(np.abs(ref(xp, nu))))
