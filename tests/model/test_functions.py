"""OpenSim's SimmSpline (Forsythe–Malcolm–Moler end conditions) and its SymPy form.
Values against OpenSim itself are in tests/opensim/test_gait.py."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.model import ModelError
from symbio.model.functions import Constant, SimmSpline, lower_splines, parse_function


def test_a_cubic_is_reproduced_exactly():
    """FMM's end conditions match the third derivative of the cubic through the end
    knots, so a cubic sampled at any knots is its own spline."""
    x = np.array([-1.0, -0.3, 0.2, 0.9, 1.7, 2.0])
    f = lambda t: 0.5 * t**3 - t**2 + 2 * t - 1  # noqa: E731
    s = SimmSpline(tuple(x), tuple(f(x)))
    t = np.linspace(-1, 2, 301)
    np.testing.assert_allclose(s.value(t), f(t), atol=1e-12)
    np.testing.assert_allclose(s.slope(t), 1.5 * t**2 - 2 * t + 2, atol=1e-11)
    np.testing.assert_allclose(s.curvature(t), 3 * t - 2, atol=1e-10)


def test_beyond_the_knots_it_continues_along_the_end_tangent():
    s = SimmSpline((0.0, 1.0, 2.0, 4.0), (0.0, 1.0, 0.0, 2.0))
    for end, sign in ((0.0, -1.0), (4.0, 1.0)):
        d = 0.7 * sign
        assert s.value(end + d) == pytest.approx(s.value(end) + s.slope(end) * d, abs=1e-13)
        assert s.curvature(end + d) == 0.0


def test_two_knots_are_a_line():
    s = SimmSpline((1.0, 3.0), (2.0, 6.0))
    assert s.value(0.0) == pytest.approx(0.0)
    assert s.slope(10.0) == pytest.approx(2.0)


def test_sympy_calls_differentiate_and_lower_to_the_numbers():
    x = (-2.0, -1.2, -0.5, 0.0, 0.4, 2.0)
    s = SimmSpline(x, (0.1, 0.3, -0.2, 0.05, 0.0, 0.4))
    q = sp.Symbol("q", real=True)
    e = s.value(2 * q) ** 2
    d2 = sp.diff(e, q, 2)
    f = sp.lambdify(q, lower_splines(d2))
    for v in (-1.3, -0.4, 0.1, 0.6, 1.4):  # inside and beyond the knots
        t = 2 * v
        expected = 8 * (s.slope(t) ** 2 + s.value(t) * s.curvature(t))
        assert f(v) == pytest.approx(expected, abs=1e-12)


def test_scaling_and_documents():
    s = SimmSpline((0.0, 1.0, 2.0), (1.0, 2.0, 0.0))
    np.testing.assert_allclose(s.scaled(3.0).value(np.linspace(-1, 3, 9)),
                               3 * s.value(np.linspace(-1, 3, 9)), atol=1e-15)
    assert parse_function(s.to_document(), "k") == s
    assert parse_function(0.25, "k") == Constant(0.25)


@pytest.mark.parametrize("bad, message", [
    ({"theta": [0.0, 0.0, 1.0], "value": [1, 2, 3]}, "increase"),
    ({"theta": [0.0, 1.0], "value": [1]}, "as many values"),
    ({"theta": [0.0, 1.0], "value": ["a", 1]}, "array of numbers"),
    ({"theta": [0.0, 1.0], "value": [0, 1], "extra": 1}, "extra"),
    ({"theta": [-120.0, -60.0, 0.0, 10.0], "value": [0, 1, 2, 3]}, "degrees typed by mistake"),
])
def test_bad_splines_name_the_key(bad, message):
    with pytest.raises(ModelError, match=message) as e:
        parse_function(bad, "joints.knee.location.xi")
    assert "joints.knee.location.xi" in str(e.value)
