"""Spline smoothing (seed 004 §4) and the optional zero-lag Butterworth low-pass.

Observed accuracy (sinusoids of one and two cycles over 1.79 s, 90 samples at ~50 Hz,
refit on 360 points, evaluated there): interior frames (0.1 s from either end) q̇ within
~2e-5 and q̈ within ~1.7e-3 of the amplitude — the cubic-spline h²ω²/12 — ends ~7e-3.
"""

from __future__ import annotations

import numpy as np
import pytest

from symbio.motion import MotionError, Smoothing, butterworth, smooth, spline_fit

T = 1.79
W = 2 * np.pi / T


def f(t):
    return np.column_stack([0.5 * np.sin(W * t) + 0.2, np.sin(2 * W * t + 0.4)])


def fd(t):
    return np.column_stack([0.5 * W * np.cos(W * t), 2 * W * np.cos(2 * W * t + 0.4)])


def fdd(t):
    return np.column_stack([-0.5 * W**2 * np.sin(W * t), -4 * W**2 * np.sin(2 * W * t + 0.4)])


def rel(err, ref):
    return np.max(np.abs(err), axis=0) / np.max(np.abs(ref), axis=0)


def test_resampled_grid_is_seed004():
    t = np.linspace(0, T, 90)
    t_out, q, qd, qdd = smooth(t, f(t))
    assert t_out.size == 360 and t_out[0] == 0 and t_out[-1] == T
    assert q.shape == qd.shape == qdd.shape == (360, 2)
    assert np.isclose(1 / np.diff(t_out).mean(), 200, rtol=0.01)  # "200 Hz"
    t1, *_ = smooth(t, f(t), Smoothing(output="samples"))
    np.testing.assert_array_equal(t1, t)


def test_spline_derivatives_close_to_analytic():
    t = np.linspace(0, T, 90)
    t_out, q, qd, qdd = smooth(t, f(t))
    inner = (t_out > 0.1) & (t_out < T - 0.1)
    assert np.all(rel(q - f(t_out), f(t_out)) < 1e-5)
    assert np.all(rel((qd - fd(t_out))[inner], fd(t_out)) < 5e-5)
    assert np.all(rel((qdd - fdd(t_out))[inner], fdd(t_out)) < 3e-3)
    assert np.all(rel(qdd - fdd(t_out), fdd(t_out)) < 1e-2)  # including the ends
    # the cubic-spline error law: q̈ error ≈ (hω)²/12 of the amplitude, not much better
    h = T / 89
    assert rel((qdd - fdd(t_out))[inner], fdd(t_out))[1] > 0.3 * (h * 2 * W) ** 2 / 12


def test_second_fit_interpolates_first():
    t = np.linspace(0, T, 90)
    y = f(t)
    once, twice = spline_fit(t, y, resample=1), spline_fit(t, y, resample=4)
    t2 = np.linspace(0, T, 360)
    np.testing.assert_allclose(twice(t2), once(t2), atol=1e-14)
    assert np.max(np.abs(twice(t2, 2) - once(t2, 2))) > 0  # a genuinely second spline


def test_butterworth_attenuates_noise():
    t = np.linspace(0, T, 90)
    truth = f(t)[:, 0]
    noisy = truth + np.random.default_rng(1).normal(0, 0.01, t.size)
    t_out, q0, _, qdd0 = smooth(t, noisy)
    _, q1, _, qdd1 = smooth(t, noisy, Smoothing(lowpass=6.0, order=4))
    inner = (t_out > 0.2) & (t_out < T - 0.2)
    ref, ref_dd = f(t_out)[:, 0], fdd(t_out)[:, 0]
    rms = lambda e: float(np.sqrt(np.mean(e**2)))  # noqa: E731
    assert rms(q1 - ref) < 0.6 * rms(q0 - ref)
    assert rms((qdd1 - ref_dd)[inner]) < 0.1 * rms((qdd0 - ref_dd)[inner])
    # a clean slow signal passes nearly unchanged (zero lag)
    clean = butterworth(t, truth, 6.0, 4)
    assert np.max(np.abs(clean - truth)[10:-10]) < 2e-3


def test_smoothing_errors():
    t = np.linspace(0, T, 90)
    with pytest.raises(MotionError, match="increase"):
        smooth(t[::-1], f(t))
    y = f(t)
    y[5, 1] = np.nan
    with pytest.raises(MotionError, match="NaN"):
        smooth(t, y)
    with pytest.raises(MotionError, match="at least 4"):
        smooth(t[:3], f(t[:3]))
    with pytest.raises(MotionError, match="Nyquist"):
        smooth(t, f(t), Smoothing(lowpass=30.0))
    uneven = np.sort(np.random.default_rng(0).uniform(0, T, 90))
    with pytest.raises(MotionError, match="uniformly"):
        smooth(uneven, f(uneven), Smoothing(lowpass=5.0))
    with pytest.raises(MotionError, match="no extrapolation"):
        smooth(t, f(t), Smoothing(output=np.array([0.0, 2.0])))
    with pytest.raises(MotionError, match="resample"):
        smooth(t, f(t), Smoothing(resample=0))


# -- quintic splines (OpenSim's; equality with its GCVSpline: tests/opensim) ---------------


def test_quintic_splines_are_natural_and_reproduce_quadratics():
    from symbio.motion.smoothing import quintic_spline

    t = np.sort(np.random.default_rng(1).uniform(0, 2, 40))
    y = 3 * t**2 - t + 0.5
    s = quintic_spline(t, y)
    np.testing.assert_allclose(s(t), y, atol=1e-12)  # interpolates
    np.testing.assert_allclose(s(t, 2), 6.0, atol=1e-8)  # a quadratic is reproduced
    for end in (t[0], t[-1]):  # natural: the third and fourth derivatives vanish at the ends
        assert abs(float(s(end, 3))) < 1e-8 and abs(float(s(end, 4))) < 1e-6


def test_quintic_accelerations_of_a_smooth_motion():
    """On the paper's raised-cosine profile at 200 Hz, the cubic spline's q̈ is off by
    2.3e-3 rad/s² (at the ends) and 2.8e-4 inside; the quintic's by 5.8e-4 at the ends
    (natural end conditions) and 5.5e-8 inside."""
    T = 1.79
    t = np.linspace(0, T, 359)
    w = 2 * np.pi / T
    q = np.deg2rad(100) * (1 - np.cos(w * t)) / 2
    qdd = np.deg2rad(100) * w**2 * np.cos(w * t) / 2
    err = {}
    for kind in ("cubic", "quintic"):
        got = spline_fit(t, q[:, None], 1, spline=kind)(t, 2)[:, 0]
        e = np.abs(got - qdd)
        err[kind] = (e.max(), e[10:-10].max())
    assert err["quintic"][0] < err["cubic"][0] / 3
    assert err["quintic"][1] < 1e-6 < err["cubic"][1] / 100


def test_spline_choice_is_checked_and_stated():
    t = np.linspace(0, 1, 5)
    with pytest.raises(MotionError, match="at least 6 samples for quintic"):
        smooth(t, t**2, Smoothing(spline="quintic"))
    with pytest.raises(MotionError, match="spline must be one of cubic, quintic"):
        smooth(t, t**2, Smoothing(spline="linear"))
    assert "quintic" in Smoothing(spline="quintic").describe()
    assert "cubic" in Smoothing().describe()


def test_opensims_filter_refuses_a_near_duplicate_time():
    """OpenSim's filter resamples at the smallest step: one near-duplicate time would turn
    a hundred samples into millions. Refused, naming the times; even jitter is accepted."""
    from symbio.motion import MotionError
    from symbio.motion.smoothing import opensim_lowpass

    t = np.linspace(0.0, 1.0, 101)
    y = np.sin(2 * np.pi * t)
    jitter = t + np.concatenate([[0.0], 1e-4 * np.sin(np.arange(99)), [0.0]])
    tj, _ = opensim_lowpass(jitter, y, 6.0, source="walk.mot")
    assert tj.size < 3 * 151
    bad = t.copy()
    bad[50] = bad[49] + 1e-7
    with pytest.raises(MotionError, match="walk.mot: column 'time'.*smallest time step"):
        opensim_lowpass(bad, y, 6.0, source="walk.mot")
