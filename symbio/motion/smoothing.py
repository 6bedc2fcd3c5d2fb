"""Smoothing and differentiation of sampled coordinates (seed 004, §4).

The paper fits cubic splines through the K = 90 samples (50 Hz), samples that first fit
on K′ = 360 points over the same interval ("200 Hz") and fits cubic splines again; q, q̇
and q̈ come from the second spline (q̈ is piecewise linear between its knots).
:func:`smooth` does exactly that (``resample = K′/K = 4``), optionally after a zero-lag
low-pass Butterworth filter (forward–backward, so the effective order is doubled and there
is no phase lag).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from symbio.motion.data import check_time
from symbio.motion.errors import MotionError
from symbio.motion.spline import (
    QUINTIC_NUMPY_KNOTS,
    QUINTIC_NUMPY_STEP_RATIO,
    NotAKnotSpline,
    natural_quintic_spline,
)

if TYPE_CHECKING:
    from scipy.interpolate import CubicSpline

Output = Literal["resampled", "samples"]
#: the spline families of :class:`Smoothing` (``--spline``)
Spline = Literal["cubic", "quintic"]
SPLINES = ("cubic", "quintic")


@dataclass(frozen=True)
class Rate:
    """Output frames at a uniform ``hz`` [Hz] from the first sample's time to the last's
    (the last frame at or before t_K)."""

    hz: float

    def times(self, t: np.ndarray) -> np.ndarray:
        n = int(np.floor((t[-1] - t[0]) * self.hz * (1 + 1e-12))) + 1
        return t[0] + np.arange(n) / self.hz


#: ``--frames`` values: where a motion's q, q̇, q̈ are evaluated
#: the highest output rate ``rate:HZ`` accepts [Hz]
MAX_RATE = 1e5
FRAMES_RULE = (
    "input, refit:N (the paper's K' = N·K, N a whole number >= 1) or rate:HZ "
    "(0 < HZ <= 100000)"
)


def parse_frames(spec: str) -> tuple[int, Output | Rate]:
    """(resample, output) of a ``--frames`` value: ``input`` (one cubic spline through
    the samples, evaluated at them), ``refit:N`` (seed 004 §4: refit on N·K points and
    evaluated there) or ``rate:HZ`` (evaluated at a uniform rate). ValueError otherwise.

    >>> parse_frames("input"), parse_frames("refit:4"), parse_frames("rate:100")
    ((1, 'samples'), (4, 'resampled'), (1, Rate(hz=100.0)))
    """
    kind, _, value = spec.strip().partition(":")
    try:
        if kind == "input" and not value:
            return 1, "samples"
        if kind == "refit":
            n = int(value)
            if n >= 1:
                return n, "resampled"
        if kind == "rate":
            hz = float(value)
            if math.isfinite(hz) and 0 < hz <= MAX_RATE:
                return 1, Rate(hz)
    except ValueError:
        pass
    raise ValueError(f"--frames {spec}: expected {FRAMES_RULE}")


@dataclass(frozen=True)
class Smoothing:
    """Options of :func:`smooth`.

    - ``resample``: K′/K, the refinement of the second spline fit (seed 004: 4, i.e.
      90 → 360 points); 1 or None fits once.
    - ``lowpass``: cut-off [Hz] of a zero-lag Butterworth low-pass applied to the samples
      before the splines (None: no filter); ``order``: its order (per pass).
    - ``filter``: ``"butterworth"`` (scipy's zero-lag ``sosfiltfilt``) or ``"opensim"``:
      what OpenSim's ID and SO tools do with their low-pass (:func:`opensim_lowpass`: pad
      half the samples at each end by odd reflection, resample at the smallest time step
      when the steps are not uniform, its 3rd-order Butterworth IIR forward and backward);
      the splines are then fitted through the padded, filtered samples (``order`` is 3).
    - ``bc_type``: boundary condition of the cubic splines (scipy ``CubicSpline``).
    - ``spline``: ``"cubic"`` (the seed's) or ``"quintic"``: the natural quintic spline
      through the samples (third and fourth derivatives zero at the ends), OpenSim's
      ``GCVSpline`` of degree 5 with zero error variance — what its tools fit to
      coordinates (``GCVSplineSet(5, …)``) — so that q̇ and q̈ are OpenSim's.
    - ``output``: where q, q̇, q̈ are evaluated: ``"resampled"`` (the K′ points of the
      second fit, np.linspace(t₁, t_K, K′)), ``"samples"`` (the original times) or an
      array of times inside [t₁, t_K].
    """

    resample: int | None = 4
    lowpass: float | None = None
    order: int = 4
    bc_type: str = "not-a-knot"
    output: Output | np.ndarray | Rate = "resampled"
    spline: Spline = "cubic"
    filter: str = "butterworth"

    def describe(self) -> str:
        parts = []
        if self.lowpass is not None and self.filter == "opensim":
            parts.append(f"OpenSim's low-pass ({self.lowpass:g} Hz, 3rd-order IIR forward and "
                         "backward, half the samples padded by odd reflection)")
        elif self.lowpass is not None:
            parts.append(f"zero-lag Butterworth low-pass, order {self.order}, {self.lowpass:g} Hz")
        parts.append("cubic splines" if self.spline == "cubic" else
                     "natural quintic splines (OpenSim's GCVSpline, degree 5, no smoothing)")
        if self.resample and self.resample > 1:
            parts.append(f"refit on {self.resample}x the samples (seed 004 sec. 4)")
        if isinstance(self.output, Rate):
            parts.append(f"evaluated at {self.output.hz:g} Hz")
        elif isinstance(self.output, str) and self.output == "samples":
            parts.append("evaluated at the input frames")
        return ", ".join(parts)


def butterworth(
    t: np.ndarray, y: np.ndarray, cutoff: float, order: int = 4, *, source: str = ""
) -> np.ndarray:
    """Zero-lag low-pass: Butterworth of ``order`` and ``cutoff`` [Hz], run forward and
    backward (``scipy.signal.sosfiltfilt``, the second-order-sections form of filtfilt)
    along axis 0. Needs uniform sampling."""
    t = check_time(t, source)
    dt = np.diff(t)
    if np.max(np.abs(dt - dt.mean())) > 1e-6 * dt.mean():
        raise MotionError(
            "the low-pass filter needs uniformly sampled data "
            f"(time steps range {dt.min():g}..{dt.max():g} s)",
            file=source,
            column="time",
        )
    fs = 1.0 / dt.mean()
    if not (0.0 < cutoff < fs / 2):
        raise MotionError(
            f"low-pass cut-off must lie in (0, {fs / 2:g}) Hz (the Nyquist frequency of "
            f"{fs:g} Hz sampling), got {cutoff!r}",
            file=source,
        )
    if int(order) != order or order < 1:
        raise MotionError(f"filter order must be a positive integer, got {order!r}", file=source)
    from scipy.signal import butter, sosfiltfilt  # the optional low-pass only: 0.5 s to load

    sos = butter(int(order), cutoff, btype="low", fs=fs, output="sos")
    try:
        return sosfiltfilt(sos, np.asarray(y, float), axis=0)
    except ValueError as exc:  # too few samples for the padding
        raise MotionError(f"cannot filter {t.size} samples: {exc}", file=source) from None


#: the low-pass filters :class:`Smoothing` knows
FILTERS = ("butterworth", "opensim")


#: ``opensim_lowpass`` refuses to resample onto more than this many times the samples (the
#: smallest step that far below the mean: near-duplicate times, not a sampling rate)
OPENSIM_RESAMPLE_LIMIT = 10


def opensim_lowpass(
    t: np.ndarray, y: np.ndarray, cutoff: float, *, source: str = ""
) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim's low-pass of coordinates in its InverseDynamicsTool and AnalyzeTool
    (``Storage::pad(size/2)`` then ``Storage::lowpassIIR``): (times, filtered values) of
    the padded samples.

    1. Pad K//2 samples at each end by odd reflection (value and slope kept: 2 y₀ − y_j,
       times likewise).
    2. If the steps are not uniform (mean step − smallest > 2.2e-16 s), resample at the
       smallest step from the first padded time with a natural quintic spline (OpenSim's
       ``resample(dt, 5)``).
    3. Its 3rd-order Butterworth IIR (bilinear, pre-warped) forward, then backward, each
       pass starting from the first four samples unfiltered (``Signal::LowpassIIR``).
    """
    t = check_time(t, source)
    y = np.asarray(y, float)
    K = t.size
    pad = K // 2
    if pad < 1:
        raise MotionError(f"cannot filter {K} samples", file=source)

    def reflect(v: np.ndarray) -> np.ndarray:
        head = 2.0 * v[0] - v[pad:0:-1]
        tail = 2.0 * v[-1] - v[-2:-2 - pad:-1]
        return np.concatenate([head, v, tail])

    tp = reflect(t)
    yp = np.stack([reflect(c) for c in np.atleast_2d(y.T)], axis=1) if y.ndim > 1 else \
        reflect(y)
    dt = float(np.min(np.diff(tp)))
    if (tp[-1] - tp[0]) / (tp.size - 1) - dt > 2.220446049250313e-16:
        n = int(np.floor((tp[-1] - tp[0]) / dt + 1e-9)) + 1
        if n > OPENSIM_RESAMPLE_LIMIT * tp.size:
            k = int(np.argmin(np.diff(t))) if t.size > 1 else 0
            raise MotionError(
                f"OpenSim's filter resamples at the smallest time step, {dt:.3g} s (between "
                f"t = {t[k]:.9g} and {t[k + 1]:.9g} s), which would turn {tp.size} samples "
                f"into {n}: the times are not evenly sampled (near-duplicate times?); use "
                "--filter butterworth, or fix the time column",
                file=source, column="time")
        grid = tp[0] + dt * np.arange(n)
        yp = quintic_spline(tp, yp)(grid)
        tp = grid
    fs = 1.0 / dt
    if not (0.0 < cutoff < fs / 2):
        raise MotionError(f"low-pass cut-off must lie in (0, {fs / 2:g}) Hz, got {cutoff!r}",
                          file=source)
    wa = math.tan(math.pi * cutoff * dt)  # tan(ω_c T / 2)
    wa2, wa3 = wa * wa, wa * wa * wa
    denom = (wa + 1.0) * (wa2 + wa + 1.0)
    a = np.array([wa3, 3 * wa3, 3 * wa3, wa3]) / denom
    b = np.array([1.0, (3 * wa3 + 2 * wa2 - 2 * wa - 3) / denom,
                  (3 * wa3 - 2 * wa2 - 2 * wa + 3) / denom,
                  (wa - 1.0) * (wa2 - wa + 1.0) / denom])

    def one_pass(x: np.ndarray) -> np.ndarray:
        out = np.array(x, float)
        for i in range(3, x.shape[0]):
            out[i] = (a[0] * x[i] + a[1] * x[i - 1] + a[2] * x[i - 2] + a[3] * x[i - 3]
                      - b[1] * out[i - 1] - b[2] * out[i - 2] - b[3] * out[i - 3])
        return out

    filtered = one_pass(one_pass(yp)[::-1])[::-1]
    return tp, filtered


def spline_fit(
    t: np.ndarray, y: np.ndarray, resample: int | None = 4, bc_type: str = "not-a-knot",
    spline: Spline = "cubic",
):
    """Cubic (or quintic) spline through (t, y), refit on ``resample``·K points of itself
    (np.linspace over the same interval) when ``resample`` > 1 (seed 004, §4).

    Not-a-knot splines of 4 points or more are :class:`~symbio.motion.spline.NotAKnotSpline`
    (scipy's ``CubicSpline``, bit for bit, without loading ``scipy.interpolate``); other
    boundary conditions and fewer points are scipy's ``CubicSpline``. ``spline="quintic"``:
    the natural quintic spline (:func:`quintic_spline`; ``bc_type`` does not apply)."""
    fit = quintic_spline if spline == "quintic" else (lambda x, v: _cubic_spline(x, v, bc_type))
    first = fit(t, y)
    if not resample or resample <= 1:
        return first
    t2 = np.linspace(t[0], t[-1], int(resample) * t.size)
    return fit(t2, first(t2))


def quintic_spline(t: np.ndarray, y: np.ndarray):
    """The natural quintic spline through (t, y) along axis 0: knots at the samples, the
    third and fourth derivatives zero at both ends — the interpolating spline of degree
    2m − 1 = 5 that minimizes ∫ (s‴)², i.e. Woltring's GCVSPL with zero error variance,
    which OpenSim's ``GCVSpline(5, …)`` fits to coordinates (checked against it in
    tests/opensim). A scipy ``BSpline``, called as ``spline(t, nu)``."""
    y = np.asarray(y, float)
    steps = np.diff(np.asarray(t, float))
    if (np.size(t) <= QUINTIC_NUMPY_KNOTS
            and steps.max() <= QUINTIC_NUMPY_STEP_RATIO * steps.min()):
        return natural_quintic_spline(t, y)  # NumPy, without loading scipy.interpolate
    from scipy.interpolate import make_interp_spline

    zero = np.zeros(y.shape[1:])  # one value per column: any number of columns
    natural = [(3, zero), (4, zero)]
    return make_interp_spline(np.asarray(t, float), y, k=5, bc_type=(natural, natural), axis=0)


def _cubic_spline(t: np.ndarray, y: np.ndarray, bc_type: str) -> NotAKnotSpline | CubicSpline:
    if bc_type == "not-a-knot" and np.size(t) >= 4:
        return NotAKnotSpline(t, y)
    from scipy.interpolate import CubicSpline

    return CubicSpline(t, y, axis=0, bc_type=bc_type)


#: the most frames a smoothed motion may have (held in memory, about 0.2 kB each; solved in
#: chunks)
MAX_SMOOTHED_FRAMES = 2_000_000


def smooth(
    t: np.ndarray, y: np.ndarray, smoothing: Smoothing | None = None, *, source: str = ""
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Smooth and differentiate samples ``y`` (K,) or (K, m) taken at times ``t`` (K,).

    Returns ``(t_out, q, q̇, q̈)`` evaluated at ``smoothing.output`` (default: the K′ points
    of the second spline fit). Errors (:class:`MotionError`) for non-increasing time, NaN,
    fewer than 4 samples, shapes that do not match.
    """
    s = smoothing or Smoothing()
    t = check_time(t, source)
    y = np.asarray(y, float)
    if y.shape[:1] != t.shape:
        raise MotionError(f"{t.size} time samples but values of shape {y.shape}", file=source)
    if s.spline not in SPLINES:
        raise MotionError(f"spline must be one of {', '.join(SPLINES)}, got {s.spline!r}",
                          file=source)
    least = 4 if s.spline == "cubic" else 6
    if t.size < least:
        raise MotionError(f"need at least {least} samples for {s.spline} splines, got {t.size}",
                          file=source)
    if not np.all(np.isfinite(y)):
        k = int(np.argwhere(~np.isfinite(y))[0][0])
        raise MotionError(f"missing value (NaN) at sample {k} (t = {float(t[k])!r})", file=source)
    if s.resample is not None and (int(s.resample) != s.resample or s.resample < 1):
        raise MotionError(f"resample must be a positive integer, got {s.resample!r}", file=source)
    fit = int(s.resample or 1) * t.size
    if isinstance(s.output, Rate):
        n_out = int((t[-1] - t[0]) * s.output.hz) + 1
    else:
        n_out = fit if isinstance(s.output, str) else np.size(s.output)
    if max(fit, n_out) > MAX_SMOOTHED_FRAMES:
        raise MotionError(
            f"{max(fit, n_out)} frames after smoothing ({t.size} samples, resample "
            f"{s.resample}): at most {MAX_SMOOTHED_FRAMES} frames are solved (the motion is "
            "held in memory); resample less or split the motion",
            file=source,
        )
    if s.filter not in FILTERS:
        raise MotionError(f"filter must be one of {', '.join(FILTERS)}, got {s.filter!r}",
                          file=source)
    if s.lowpass is not None and s.filter == "opensim":
        t_fit, y_fit = opensim_lowpass(t, y, s.lowpass, source=source)
        spline = spline_fit(t_fit, y_fit, s.resample, s.bc_type, s.spline)
    else:
        if s.lowpass is not None:
            y = butterworth(t, y, s.lowpass, s.order, source=source)
        spline = spline_fit(t, y, s.resample, s.bc_type, s.spline)
    if isinstance(s.output, str):
        if s.output == "resampled":
            k2 = int(s.resample or 1) * t.size
            t_out = np.linspace(t[0], t[-1], k2) if k2 != t.size else t.copy()
        elif s.output == "samples":
            t_out = t.copy()
        else:
            raise MotionError(
                f"output must be 'resampled', 'samples' or an array of times, got {s.output!r}",
                file=source,
            )
    elif isinstance(s.output, Rate):
        t_out = s.output.times(t)
    else:
        t_out = check_time(np.asarray(s.output, float), source)
        # OpenSim's filter resamples from the padded start: its grid can sit a fraction of
        # a step outside the samples (subject01's ID: −5e-7 s), inside the padded fit
        slack = float(np.min(np.diff(t))) if (s.lowpass is not None and
                                              s.filter == "opensim") else 1e-12
        if t_out[0] < t[0] - slack or t_out[-1] > t[-1] + slack:
            raise MotionError(
                f"output times {t_out[0]:g}..{t_out[-1]:g} s leave the data's interval "
                f"{t[0]:g}..{t[-1]:g} s (no extrapolation)",
                file=source,
            )
    return t_out, spline(t_out), spline(t_out, 1), spline(t_out, 2)
