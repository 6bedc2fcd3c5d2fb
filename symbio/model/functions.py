"""Functions of one joint angle that model files hold as data: OpenSim's ``SimmSpline``
(the knee's moving centre, moving path points) and constants.

A :class:`SimmSpline` is the interpolating cubic spline of Forsythe, Malcolm and Moler
(*Computer Methods for Mathematical Computations*, 1977, routine SPLINE) that OpenSim's
``SimmSpline`` computes: the end conditions match the third derivative of the cubic
through the first (last) four knots; outside the knots it continues along the end
tangent (OpenSim's extrapolation). It is evaluated over any scalar type: NumPy arrays
(by interval search) or SymPy (a ``Piecewise`` of the cubics, whose derivatives SymPy takes
exactly and the printers emit as conditionals).

>>> s = SimmSpline((0.0, 1.0, 2.0, 3.0), (0.0, 1.0, 8.0, 27.0))   # x³ through 4 knots
>>> round(float(s.value(1.5)), 12)
3.375
>>> Constant(0.25).value(2.0)
0.25
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["AngleFunction", "Constant", "SimmSpline", "parse_function"]


class AngleFunction:
    """A function f(θ) of one joint angle [rad]; subclasses: :class:`Constant`,
    :class:`SimmSpline`."""

    def value(self, theta: Any) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def slope(self, theta: Any) -> Any:  # pragma: no cover - abstract
        """df/dθ."""
        raise NotImplementedError

    def scaled(self, k: float) -> AngleFunction:  # pragma: no cover - abstract
        raise NotImplementedError

    def to_document(self) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def is_constant(self) -> bool:
        return False


@dataclass(frozen=True)
class Constant(AngleFunction):
    """f(θ) = ``c``."""

    c: float

    def value(self, theta: Any) -> Any:
        return self.c

    def slope(self, theta: Any) -> Any:
        return 0.0 if not _is_symbolic(theta) else 0

    def curvature(self, theta: Any) -> Any:
        return 0.0

    def scaled(self, k: float) -> Constant:
        return Constant(self.c * k)

    def to_document(self) -> float:
        return float(self.c)

    @property
    def is_constant(self) -> bool:
        return True


@dataclass(frozen=True)
class SimmSpline(AngleFunction):
    """OpenSim's ``SimmSpline`` through knots (``x`` [rad], ``y``): cubic pieces
    y_i + b_i t + c_i t² + d_i t³ (t = θ − x_i) on [x_i, x_{i+1}], linear beyond the ends."""

    x: tuple[float, ...]
    y: tuple[float, ...]
    b: tuple[float, ...] = field(init=False, repr=False, compare=False)
    c: tuple[float, ...] = field(init=False, repr=False, compare=False)
    d: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        x = tuple(float(v) for v in self.x)
        y = tuple(float(v) for v in self.y)
        if len(x) != len(y) or len(x) < 2:
            raise ValueError("a spline needs as many values as knots, and two or more")
        if not all(math.isfinite(v) for v in x + y):
            raise ValueError("knots and values must be finite")
        if any(b <= a for a, b in zip(x[:-1], x[1:], strict=True)):
            raise ValueError("knots must increase strictly")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        b, c, d = _fmm_coefficients(x, y)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "d", d)

    @property
    def is_constant(self) -> bool:
        return all(v == self.y[0] for v in self.y)

    def scaled(self, k: float) -> SimmSpline:
        """k·f (the spline of the scaled values: the coefficients are linear in y)."""
        return SimmSpline(self.x, tuple(k * v for v in self.y))

    def to_document(self) -> dict[str, list[float]]:
        return {"theta": list(self.x), "value": list(self.y)}

    def value(self, theta: Any) -> Any:
        """f(θ) for a number, a NumPy array or a SymPy expression (for SymPy an opaque call
        ``simm_<digest>_d0(θ)`` whose derivatives are the spline's: the derivation stays
        small; :func:`lower_splines` turns calls into ``Piecewise`` cubics for evaluation)."""
        if _is_symbolic(theta):
            return spline_call(self, 0, theta)
        t = np.asarray(theta, float)
        x = np.asarray(self.x)
        n = len(x)
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, n - 2)
        dt = t - x[i]
        y, b, c, d = (np.asarray(v) for v in (self.y, self.b, self.c, self.d))
        inside = y[i] + dt * (b[i] + dt * (c[i] + dt * d[i]))
        below = y[0] + b[0] * (t - x[0])
        above = y[-1] + b[-1] * (t - x[-1])
        out = np.where(t < x[0], below, np.where(t > x[-1], above, inside))
        return float(out) if out.ndim == 0 else out

    def slope(self, theta: Any) -> Any:
        """df/dθ (the end tangent beyond the knots)."""
        if _is_symbolic(theta):
            return spline_call(self, 1, theta)
        t = np.asarray(theta, float)
        x = np.asarray(self.x)
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        dt = t - x[i]
        b, c, d = (np.asarray(v) for v in (self.b, self.c, self.d))
        inside = b[i] + dt * (2.0 * c[i] + 3.0 * dt * d[i])
        out = np.where(t < x[0], b[0], np.where(t > x[-1], b[-1], inside))
        return float(out) if out.ndim == 0 else out

    def curvature(self, theta: Any) -> Any:
        """d²f/dθ² (numbers or arrays; 0 beyond the knots)."""
        t = np.asarray(theta, float)
        x = np.asarray(self.x)
        i = np.clip(np.searchsorted(x, t, side="right") - 1, 0, len(x) - 2)
        dt = t - x[i]
        c, d = np.asarray(self.c), np.asarray(self.d)
        out = np.where((t < x[0]) | (t > x[-1]), 0.0, 2.0 * c[i] + 6.0 * dt * d[i])
        return float(out) if out.ndim == 0 else out

    def piecewise(self, theta: Any, order: int = 0) -> Any:
        """The ``order``-th derivative of f at the SymPy expression θ as a ``Piecewise`` of
        the pieces (cubics inside the knots, the end tangent outside)."""
        import sympy as sp

        x, y, b, c, d = self.x, self.y, self.b, self.c, self.d
        F = sp.Float
        t = sp.Dummy("t", real=True)

        def cubic(i: int):
            dt = t - F(x[i])
            return F(y[i]) + dt * (F(b[i]) + dt * (F(c[i]) + dt * F(d[i])))

        lo = F(y[0]) + F(b[0]) * (t - F(x[0]))
        hi = F(y[-1]) + F(b[-1]) * (t - F(x[-1]))
        inner = [cubic(i) for i in range(len(x) - 1)]
        exprs = [lo, *inner, hi]
        exprs = [sp.expand(sp.diff(e, t, order)) if order else e for e in exprs]
        exprs = [e.xreplace({t: theta}) for e in exprs]
        pieces = [(exprs[0], theta < F(x[0]))]
        for i in range(len(x) - 1):
            pieces.append((exprs[1 + i], theta <= F(x[i + 1])))
        pieces.append((exprs[-1], True))
        return sp.Piecewise(*pieces)


def _is_symbolic(v: Any) -> bool:
    return type(v).__module__.startswith("sympy")


def _fmm_coefficients(x: tuple[float, ...], y: tuple[float, ...]):
    """b, c, d of the Forsythe–Malcolm–Moler spline (as OpenSim's SimmSpline computes
    them; ``y`` values at the knots ``x``)."""
    n = len(x)
    b, c, d = [0.0] * n, [0.0] * n, [0.0] * n
    if n < 3:  # a straight line
        t = (y[1] - y[0]) / (x[1] - x[0])
        return (t, t), (0.0, 0.0), (0.0, 0.0)
    nm1 = n - 1
    d[0] = x[1] - x[0]
    c[1] = (y[1] - y[0]) / d[0]
    for i in range(1, nm1):
        d[i] = x[i + 1] - x[i]
        b[i] = 2.0 * (d[i - 1] + d[i])
        c[i + 1] = (y[i + 1] - y[i]) / d[i]
        c[i] = c[i + 1] - c[i]
    # end conditions: third derivatives from the cubics through the end knots
    b[0], b[nm1] = -d[0], -d[n - 2]
    c[0] = c[nm1] = 0.0
    if n > 3:
        c[0] = c[2] / (x[3] - x[1]) - c[1] / (x[2] - x[0])
        c[nm1] = c[n - 2] / (x[nm1] - x[n - 3]) - c[n - 3] / (x[n - 2] - x[n - 4])
        c[0] = c[0] * d[0] ** 2 / (x[3] - x[0])
        c[nm1] = -c[nm1] * d[n - 2] ** 2 / (x[nm1] - x[n - 4])
    for i in range(1, n):  # forward elimination
        t = d[i - 1] / b[i - 1]
        b[i] -= t * d[i - 1]
        c[i] -= t * c[i - 1]
    c[nm1] /= b[nm1]  # back substitution
    for i in range(n - 2, -1, -1):
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
    b[nm1] = (y[nm1] - y[n - 2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[nm1])
    for i in range(nm1):
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
        d[i] = (c[i + 1] - c[i]) / d[i]
        c[i] = 3.0 * c[i]
    c[nm1] = 3.0 * c[nm1]
    d[nm1] = d[n - 2]
    return tuple(b), tuple(c), tuple(d)


def parse_function(value: Any, key: str) -> AngleFunction:
    """A number (a constant, in metres) or ``{theta = [...] (rad), value = [...] (m)}``
    (a SimmSpline) from a model file."""
    from symbio.model.errors import ModelError
    from symbio.model.reader import Table

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value):
            raise ModelError(f"expected a finite number, got {value}", key=key)
        return Constant(float(value))
    t = Table(value, key)
    xs, ys = t.raw("theta"), t.raw("value")
    t.finish()
    for name, arr in (("theta", xs), ("value", ys)):
        if not isinstance(arr, list) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in arr
        ):
            raise ModelError("expected an array of numbers", key=f"{key}.{name}")
    wild = [v for v in xs if not abs(v) <= 2 * math.pi]
    if wild:
        raise ModelError(f"expected joint angles within ±2π rad (±360 deg), got {wild[0]:g}: "
                         "theta is in radians (degrees typed by mistake?)", key=f"{key}.theta")
    try:
        return SimmSpline(tuple(xs), tuple(ys))
    except ValueError as e:
        raise ModelError(f"{e} (theta: {len(xs)} knots, value: {len(ys)})", key=key) from None


#: (spline, derivative order) → its SymPy function class
_CALLS: dict[tuple[SimmSpline, int], type] = {}


def spline_call(spline: SimmSpline, order: int, theta: Any) -> Any:
    """The SymPy call ``simm_<digest>_d<order>(θ)``: the ``order``-th derivative of
    ``spline`` at θ, differentiated by SymPy through the next order (zero from the fourth:
    the pieces are cubic)."""
    import hashlib

    import sympy as sp

    if order >= 4:
        return sp.Integer(0)
    cls = _CALLS.get((spline, order))
    if cls is None:
        digest = hashlib.sha1(repr((spline.x, spline.y)).encode()).hexdigest()[:10]

        def fdiff(self, argindex: int = 1):
            return spline_call(spline, order + 1, self.args[0])

        cls = type(f"simm_{digest}_d{order}", (sp.Function,), {
            "nargs": 1, "fdiff": fdiff, "_eval_is_real": lambda self: True,
            "_simm_spline": spline, "_simm_order": order,
        })
        _CALLS[(spline, order)] = cls
    return cls(theta)


def lower_splines(expr: Any) -> Any:
    """``expr`` with every spline call replaced by its ``Piecewise`` (for lambdify and
    the printers, after common subexpressions are taken out)."""
    if not hasattr(expr, "atoms"):
        return expr
    calls = [a for a in expr.atoms(_applied()) if hasattr(type(a), "_simm_spline")]
    if not calls:
        return expr
    return expr.xreplace({
        a: type(a)._simm_spline.piecewise(lower_splines(a.args[0]), type(a)._simm_order)
        for a in calls
    })


def _applied():
    import sympy as sp

    return sp.Function
