"""De Groote et al. (2016) curves (symbio.model.muscle_curves): the values they are defined by,
NumPy and SymPy alike, derivatives against finite differences (OpenSim's own values:
tests/opensim/test_import.py)."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.model.muscle_curves import DeGroote2016

C = DeGroote2016()


def test_the_defining_values():
    assert C.active_force_length(1.0) == pytest.approx(1.0, abs=1e-12)
    assert C.force_velocity(0.0) == pytest.approx(1.0, abs=1e-12)
    assert C.passive_force_length(1.6) == pytest.approx(1.0, abs=1e-12)  # e0 = 0.6
    assert C.passive_force_length(0.2) == pytest.approx(0.0, abs=1e-15)
    assert C.tendon_force_length(1.0) == pytest.approx(0.0, abs=1e-15)
    assert C.tendon_force_length(1.049) == pytest.approx(1.0, abs=1e-12)
    other = DeGroote2016(passive_strain=0.5, tendon_strain=0.04)
    assert other.passive_force_length(1.5) == pytest.approx(1.0, abs=1e-12)
    assert other.tendon_force_length(1.04) == pytest.approx(1.0, abs=1e-12)


def test_shapes():
    l_tilde = np.linspace(0.3, 1.8, 200)
    f_l = C.active_force_length(l_tilde)
    assert l_tilde[np.argmax(f_l)] == pytest.approx(1.0, abs=0.05) and f_l.max() < 1.01
    v = np.linspace(-1.0, 1.0, 201)
    f_v = C.force_velocity(v)
    assert np.all(np.diff(f_v) > 0)  # shortening faster: less force
    assert f_v[0] == pytest.approx(0.0, abs=0.02) and 1.5 < f_v[-1] < 1.9  # eccentric
    np.testing.assert_allclose(C.force_velocity_inverse(f_v), v, atol=1e-12)
    assert np.all(np.diff(C.passive_force_length(l_tilde)) > 0)


def test_sympy_expressions_equal_the_numbers_and_their_derivatives():
    x = sp.Symbol("x", real=True)
    pairs = [(C.active_force_length, np.linspace(0.4, 1.7, 9)),
             (C.passive_force_length, np.linspace(0.8, 1.7, 9)),
             (C.force_velocity, np.linspace(-0.9, 0.9, 9)),
             (C.tendon_force_length, np.linspace(0.99, 1.05, 9))]
    h = 1e-6
    for curve, pts in pairs:
        expr = curve(x, lib=sp)
        f = sp.lambdify(x, expr, "numpy")
        df = sp.lambdify(x, sp.diff(expr, x), "numpy")
        np.testing.assert_allclose(f(pts), curve(pts), rtol=1e-13, atol=1e-14)
        fd = (curve(pts + h) - curve(pts - h)) / (2 * h)
        np.testing.assert_allclose(df(pts), fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("kw", [dict(passive_strain=0.0), dict(tendon_strain=-0.1),
                                dict(passive_strain=float("nan")),
                                dict(min_fiber_length=1.0)])
def test_bad_parameters(kw):
    with pytest.raises(ValueError):
        DeGroote2016(**kw)


def test_rigid_tendon_fibre_kinematics_against_finite_differences():
    """v^M = d l^M/dt when the musculotendon length moves, and the pennation keeps the
    fibre height l^M sin α = l^M_0 sin α₀."""
    from symbio.model.muscle_curves import rigid_tendon_fiber

    t = np.linspace(0.0, 1.0, 2001)
    l_mt = 0.30 + 0.03 * np.sin(3 * t)
    v_mt = 0.09 * np.cos(3 * t)
    l_opt, l_slack, alpha = 0.12, 0.19, np.deg2rad(12.0)
    l_m, v_m, cos_a = rigid_tendon_fiber(l_mt, v_mt, l_opt, l_slack, alpha)
    np.testing.assert_allclose(v_m[1:-1], np.gradient(l_m, t)[1:-1], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(l_m * np.sqrt(1 - cos_a**2), l_opt * np.sin(alpha), rtol=1e-12)
    straight = rigid_tendon_fiber(l_mt, v_mt, l_opt, l_slack, 0.0)
    np.testing.assert_allclose(straight[0], l_mt - l_slack)
    with pytest.raises(ValueError):
        rigid_tendon_fiber(l_mt, v_mt, -1.0, l_slack, alpha)


def test_thelen_published_values_and_continuity():
    """Thelen (2003): f_L(1) = 1 and f_L(1 ± √γ) = e⁻¹; f_PE(1 + ε₀) = 1 and 0 up to l̃ = 1;
    f_V(0) = 1, f_V(−1) = 0 (the maximum shortening velocity), f_V → F_len from below and
    linear beyond 0.95 F_len; every piece meets the next (continuous, monotone)."""
    import math

    import sympy as sp

    from symbio.model.muscle_curves import Thelen2003

    c = Thelen2003()
    assert c.active_force_length(1.0) == 1.0
    assert c.active_force_length(1.0 + math.sqrt(0.45)) == pytest.approx(math.exp(-1))
    assert c.passive_force_length(1.6) == pytest.approx(1.0)
    assert c.passive_force_length(np.array([0.5, 1.0])).tolist() == [0.0, 0.0]
    assert c.force_velocity(0.0) == 1.0 and c.force_velocity(-1.0) == 0.0
    assert c.force_velocity(-0.5) == pytest.approx(0.5 / 3.0)  # (1 − 0.5)/(1 + 0.5/0.25)
    v = np.linspace(-1.5, 2.0, 35_001)
    f = c.force_velocity(v)
    assert np.all(np.diff(f) >= -1e-15) and np.max(np.abs(np.diff(f))) < 1e-3  # no jumps
    # 0.95 F_len is where the linear extension starts, and it rises past F_len
    assert np.max(f) > 1.4 > 0.95 * 1.4
    # SymPy pieces give the NumPy numbers
    x = sp.Symbol("x")
    for fn, pts in ((c.force_velocity, [-1.2, -0.3, 0.05, 0.6]),
                    (c.passive_force_length, [0.8, 1.3])):
        e = fn(x, sp)
        for p in pts:
            assert float(e.subs(x, p)) == pytest.approx(float(fn(p)), abs=1e-15)


def test_thelen_units_parse_and_round_trip():
    from symbio.model import load_model, model_to_document, set_parameter
    from symbio.model.muscle_curves import Thelen2003
    from symbio.model.parse import build_model

    m = set_parameter(load_model("upper_limb_hill"), "muscles.m3.physiology.curves",
                      "Thelen2003")
    assert isinstance(m.muscle("m3").physiology.curves, Thelen2003)
    doc = model_to_document(m)
    assert doc["muscles"]["m3"]["physiology"]["curves"] == "Thelen2003"
    assert build_model(doc).muscle("m3").physiology == m.muscle("m3").physiology
