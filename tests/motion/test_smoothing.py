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
