"""Cubic interpolating splines with not-a-knot ends, in NumPy.

The spline of :func:`symbio.motion.smoothing.spline_fit` (seed 004, §4): the same spline as
``scipy.interpolate.CubicSpline(x, y, axis=0, bc_type="not-a-knot")`` — the same equations
for the knot slopes (the tridiagonal system scipy solves with ``solve_banded``), the same
Hermite coefficients and piecewise evaluation — agreeing with it to rounding
(``tests/motion/test_spline.py``), without loading ``scipy.interpolate`` (about half a
second, most of a ``symbio solve``). Other boundary conditions use scipy.

>>> import numpy as np
>>> x = np.linspace(0.0, 1.0, 6)
>>> s = NotAKnotSpline(x, x**3)
>>> [round(float(v), 12) for v in (s(0.5), s(0.5, 1), s(0.5, 2))]  # exact for a cubic
[0.125, 0.75, 3.0]
"""

from __future__ import annotations

import numpy as np


class NotAKnotSpline:
    """The not-a-knot cubic spline through (x, y) along axis 0 (x strictly increasing, at
    least 4 points); called as ``spline(xp, nu)`` for the ``nu``-th derivative (0, 1, 2, 3)
    at ``xp``, extrapolating the end pieces like scipy's ``CubicSpline``."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        if x.ndim != 1 or x.size < 4 or y.shape[:1] != x.shape:
            raise ValueError("need x of shape (n,), n >= 4, and y of shape (n, ...)")
        dx = np.diff(x)
        if not np.all(dx > 0):
            raise ValueError("x must be strictly increasing")
        self.x = x
        self._shape = y.shape[1:]
        yy = y.reshape(x.size, -1)
        self.c = _coefficients(x, dx, yy)

    def __call__(self, xp, nu: int = 0) -> np.ndarray:
        xp = np.asarray(xp, float)
        flat = xp.reshape(-1)
        # the piece of each point: x[i] <= xp < x[i+1], the last knot in the last piece
        i = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, self.x.size - 2)
        h = (flat - self.x[i])[:, None]
        c0, c1, c2, c3 = (self.c[k][i] for k in range(4))
        # the sum of the terms from the lowest power up, as scipy's PPoly evaluates it
        if nu == 0:
            h2 = h * h
            v = c3 + c2 * h + c1 * h2 + c0 * (h2 * h)
        elif nu == 1:
            v = c2 + c1 * h * 2.0 + c0 * (h * h) * 3.0
        elif nu == 2:
            v = c1 * 2.0 + c0 * h * 6.0
        elif nu == 3:
            v = c0 * 6.0 + 0.0 * h
        else:
            raise ValueError(f"nu must be 0, 1, 2 or 3, got {nu!r}")
        return v.reshape(xp.shape + self._shape)


def _coefficients(x: np.ndarray, dx: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The (4, n − 1, m) local coefficients of the pieces: c[0] (x − x_i)³ + … + c[3]."""
    n = x.size
    slope = np.diff(y, axis=0) / dx[:, None]
    # the tridiagonal system for the knot slopes s (scipy's, row by row): sub, diag, sup, rhs
    sub = np.zeros(n)
    diag = np.zeros(n)
    sup = np.zeros(n)
    b = np.empty_like(y)
    sub[1:-1] = dx[1:]
    diag[1:-1] = 2.0 * (dx[:-1] + dx[1:])
    sup[1:-1] = dx[:-1]
    b[1:-1] = 3.0 * (dx[1:, None] * slope[:-1] + dx[:-1, None] * slope[1:])
    # not-a-knot: the third derivative is continuous at the second and last-but-one knots
    d = x[2] - x[0]
    diag[0], sup[0] = dx[1], d
    b[0] = ((dx[0] + 2.0 * d) * dx[1] * slope[0] + dx[0] ** 2 * slope[1]) / d
    d = x[-1] - x[-3]
    sub[-1], diag[-1] = d, dx[-2]
    b[-1] = (dx[-1] ** 2 * slope[-2] + (2.0 * d + dx[-1]) * dx[-2] * slope[-1]) / d
    s = _tridiagonal(sub, diag, sup, b)
    # cubic Hermite pieces through the values and slopes
    t = (s[:-1] + s[1:] - 2.0 * slope) / dx[:, None]
    c = np.empty((4, n - 1, y.shape[1]))
    c[0] = t / dx[:, None]
    c[1] = (slope - s[:-1]) / dx[:, None] - t
    c[2] = s[:-1]
    c[3] = y[:-1]
    return c


#: from this many knots the tridiagonal system is solved by LAPACK's ``dgtsv`` (through
#: ``scipy.linalg``, a quarter of a second to import; in Python it costs about 1 µs per knot)
LAPACK_FROM_KNOTS = 100_000


def _tridiagonal(sub: np.ndarray, diag: np.ndarray, sup: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve the tridiagonal system (row i: sub[i] s[i−1] + diag[i] s[i] + sup[i] s[i+1] =
    b[i]) for every column of b (n, m), by elimination with partial pivoting between
    neighbouring rows, step for step LAPACK's ``gtsv`` (which scipy's ``solve_banded`` calls
    for a tridiagonal system): the not-a-knot first and last rows are not diagonally
    dominant. A few columns are solved one at a time in Python floats (faster than NumPy
    on rows of a few numbers), many as rows of NumPy arrays: the same operations either way."""
    b = np.asarray(b, float)
    if b.shape[0] >= LAPACK_FROM_KNOTS:  # long motions: LAPACK's gtsv itself
        from scipy.linalg.lapack import dgtsv

        *_, s, info = dgtsv(sub[1:], diag, sup[:-1], b)
        if info != 0:
            raise ValueError(f"the spline's knot-slope system is singular (gtsv info {info})")
        return s
    if b.shape[1] <= 8:
        cols = [_gtsv(sub, diag, sup, col) for col in b.T.tolist()]
        return np.array(cols, float).T.reshape(b.shape)
    return np.array(_gtsv(sub, diag, sup, list(b)), float)


def _gtsv(sub: np.ndarray, diag: np.ndarray, sup: np.ndarray, rhs: list) -> list:
    """:func:`_tridiagonal` of one right-hand side ``rhs`` (a list of floats, or of NumPy
    rows for several at once); returns the solution as a list of the same."""
    n = len(rhs)
    # the rows as they are eliminated: row i holds up to three entries (i, i+1, i+2)
    a0 = diag.tolist()  # entry on the diagonal
    a1 = sup.tolist()  # entry right of it
    a2 = [0.0] * n  # fill-in two right of it (after a swap)
    lo = sub.tolist()
    rhs = list(rhs)
    for i in range(n - 1):
        below = lo[i + 1]
        if abs(a0[i]) >= abs(below):  # no swap: eliminate row i+1 with row i (no fill-in)
            if below != 0.0:
                f = below / a0[i]
                a0[i + 1] -= f * a1[i]
                rhs[i + 1] = rhs[i + 1] - f * rhs[i]
        else:  # swap rows i and i+1, then eliminate
            f = a0[i] / below
            r1, r2, ri = a0[i + 1], a1[i + 1], rhs[i + 1]
            n1, n2 = a1[i] - f * r1, a2[i] - f * r2
            rhs[i + 1] = rhs[i] - f * ri
            a0[i], a1[i], a2[i], rhs[i] = below, r1, r2, ri
            a0[i + 1], a1[i + 1] = n1, n2
    out = [0.0] * n
    out[n - 1] = rhs[n - 1] / a0[n - 1]
    if n > 1:
        out[n - 2] = (rhs[n - 2] - a1[n - 2] * out[n - 1]) / a0[n - 2]
    for i in range(n - 3, -1, -1):
        out[i] = (rhs[i] - a1[i] * out[i + 1] - a2[i] * out[i + 2]) / a0[i]
    return out
