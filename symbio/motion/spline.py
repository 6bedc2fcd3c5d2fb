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


def _knots(x, y, least: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, y, Δx) as float arrays, x of shape (n,) with n ≥ ``least`` strictly increasing
    and y of shape (n, ...); else a ValueError."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    if x.ndim != 1 or x.size < least or y.shape[:1] != x.shape:
        raise ValueError(f"need x of shape (n,), n >= {least}, and y of shape (n, ...)")
    dx = np.diff(x)
    if not np.all(dx > 0):
        raise ValueError("x must be strictly increasing")
    return x, y, dx


class NotAKnotSpline:
    """The not-a-knot cubic spline through (x, y) along axis 0 (x strictly increasing, at
    least 4 points); called as ``spline(xp, nu)`` for the ``nu``-th derivative (0, 1, 2, 3)
    at ``xp``, extrapolating the end pieces like scipy's ``CubicSpline``."""

    def __init__(self, x: np.ndarray, y: np.ndarray) -> None:
        x, y, dx = _knots(x, y, 4)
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


class _PiecewisePolynomial:
    """Pieces c[k] (x − x_i)^k, k = 0…degree, on [x_i, x_{i+1}], the end pieces extended
    beyond the knots (as scipy's splines extrapolate); ``spline(xp, nu)``."""

    def __init__(self, x: np.ndarray, coefficients: np.ndarray, shape: tuple) -> None:
        self.x = x
        self.c = coefficients  # (degree + 1, n − 1, m), lowest power first
        self._shape = shape

    def __call__(self, xp, nu: int = 0) -> np.ndarray:
        xp = np.asarray(xp, float)
        flat = xp.reshape(-1)
        i = np.clip(np.searchsorted(self.x, flat, side="right") - 1, 0, self.x.size - 2)
        h = (flat - self.x[i])[:, None]
        degree = self.c.shape[0] - 1
        if not 0 <= nu <= degree:
            raise ValueError(f"nu must be 0..{degree}, got {nu!r}")
        v = np.zeros((flat.size, self.c.shape[2]))
        for k in range(degree, nu - 1, -1):  # Horner on the nu-th derivative
            factor = float(np.prod(np.arange(k - nu + 1, k + 1))) if nu else 1.0
            v = v * h + factor * self.c[k][i]
        return v.reshape(xp.shape + self._shape)


def natural_cubic_spline(x: np.ndarray, y: np.ndarray) -> _PiecewisePolynomial:
    """The natural cubic spline through (x, y) along axis 0 (second derivative zero at both
    ends): ``scipy.interpolate.CubicSpline(x, y, bc_type="natural")`` without loading
    scipy.interpolate — OpenSim's ``GCVSpline`` of degree 3 without smoothing, with which
    its ExternalForce interpolates load data (tests/motion/test_spline.py)."""
    x, y, dx = _knots(x, y, 3)
    yy = y.reshape(x.size, -1)
    n = x.size
    slope = np.diff(yy, axis=0) / dx[:, None]
    # knot slopes s: the natural end rows 2 s0 + s1 = 3 slope0 (and at the end likewise)
    sub, diag, sup = np.zeros(n), np.zeros(n), np.zeros(n)
    b = np.empty_like(yy)
    sub[1:-1] = dx[1:]
    diag[1:-1] = 2.0 * (dx[:-1] + dx[1:])
    sup[1:-1] = dx[:-1]
    b[1:-1] = 3.0 * (dx[1:, None] * slope[:-1] + dx[:-1, None] * slope[1:])
    diag[0], sup[0], b[0] = 2.0, 1.0, 3.0 * slope[0]
    sub[-1], diag[-1], b[-1] = 1.0, 2.0, 3.0 * slope[-1]
    s = _tridiagonal(sub, diag, sup, b)
    t = (s[:-1] + s[1:] - 2.0 * slope) / dx[:, None]
    c = np.empty((4, n - 1, yy.shape[1]))
    c[0] = yy[:-1]
    c[1] = s[:-1]
    c[2] = (slope - s[:-1]) / dx[:, None] - t
    c[3] = t / dx[:, None]
    return _PiecewisePolynomial(x, c, y.shape[1:])


def _block_tridiagonal(L: np.ndarray, D: np.ndarray, U: np.ndarray, R: np.ndarray) -> np.ndarray:
    """X (n, 2, C) of  L_j X_{j−1} + D_j X_j + U_j X_{j+1} = R_j  (2 × 2 blocks; L_0 and
    U_{n−1} unused) by block elimination (the block Thomas algorithm): O(n), each 2 × 2
    pivot block inverted in closed form. Raises ValueError when a pivot block is singular."""
    n = D.shape[0]
    G = np.empty((n, 2, 2))  # D′_j⁻¹ U_j
    Y = np.empty_like(R)  # D′_j⁻¹ R′_j
    Ll, Dl, Ul = L.tolist(), D.tolist(), U.tolist()
    g = [[0.0, 0.0], [0.0, 0.0]]
    prev_y = np.zeros(R.shape[1:])
    for j in range(n):
        (a, b), (c, d) = Dl[j]
        rj = R[j]
        if j:
            (l00, l01), (l10, l11) = Ll[j]
            a -= l00 * g[0][0] + l01 * g[1][0]
            b -= l00 * g[0][1] + l01 * g[1][1]
            c -= l10 * g[0][0] + l11 * g[1][0]
            d -= l10 * g[0][1] + l11 * g[1][1]
            rj = rj - np.array([[l00, l01], [l10, l11]]) @ prev_y
        det = a * d - b * c
        if not abs(det) > 1e-300:
            raise ValueError("the spline's system is singular")
        inv = [[d / det, -b / det], [-c / det, a / det]]
        (u00, u01), (u10, u11) = Ul[j]
        g = [[inv[0][0] * u00 + inv[0][1] * u10, inv[0][0] * u01 + inv[0][1] * u11],
             [inv[1][0] * u00 + inv[1][1] * u10, inv[1][0] * u01 + inv[1][1] * u11]]
        G[j] = g
        prev_y = Y[j] = np.array(inv) @ rj
    X = np.empty_like(R)
    X[-1] = Y[-1]
    for j in range(n - 2, -1, -1):
        X[j] = Y[j] - G[j] @ X[j + 1]
    return X


#: up to this many knots, and steps that differ by at most this ratio, the natural quintic
#: spline is solved in NumPy (block elimination, about 17 µs per knot in Python; its
#: Hermite form loses digits on very uneven knots); otherwise scipy's make_interp_spline
#: (B-splines, banded, a third of a second to import) takes over
QUINTIC_NUMPY_KNOTS = 5000
QUINTIC_NUMPY_STEP_RATIO = 1.5


def natural_quintic_spline(x: np.ndarray, y: np.ndarray) -> _PiecewisePolynomial:
    """The natural quintic spline through (x, y) along axis 0 (third and fourth derivatives
    zero at both ends; C⁴ at the knots) — OpenSim's ``GCVSpline(5, …)`` without smoothing,
    the spline its tools fit to coordinates. Quintic Hermite pieces in the knot values,
    slopes m and second derivatives k; continuity of the third and fourth derivatives at the
    interior knots and the four end conditions give 2n equations for (m, k), block
    tridiagonal in the knots (2 × 2 blocks), solved by block elimination in O(n)
    (n ≤ :data:`QUINTIC_NUMPY_KNOTS`). Equal to scipy's ``make_interp_spline(x, y, k=5,
    bc_type=(natural, natural))`` to rounding (tests/motion/test_spline.py)."""
    x, y, dx = _knots(x, y, 6)
    n = x.size
    yy = y.reshape(n, -1)
    h = dx
    # a3, a4, a5 of each piece from R = (y1 − y0 − m0 h − k0 h²/2, m1 − m0 − k0 h, k1 − k0)
    M = np.stack([np.stack([h**3, h**4, h**5], -1), np.stack([3 * h**2, 4 * h**3, 5 * h**4], -1),
                  np.stack([6 * h, 12 * h**2, 20 * h**3], -1)], 1)
    Minv = np.linalg.inv(M)  # (n−1, 3, 3)
    zero, one = np.zeros_like(h), np.ones_like(h)
    # R as rows over u = (y0, m0, k0, y1, m1, k1)
    R = np.stack([np.stack([-one, -h, -h**2 / 2, one, zero, zero], -1),
                  np.stack([zero, -one, -h, zero, one, zero], -1),
                  np.stack([zero, zero, -one, zero, zero, one], -1)], 1)  # (n−1, 3, 6)
    A = Minv @ R  # a3, a4, a5 over u
    hh = h[:, None]
    d3_0 = 6 * A[:, 0]
    d3_h = 6 * A[:, 0] + 24 * hh * A[:, 1] + 60 * hh**2 * A[:, 2]
    d4_0 = 24 * A[:, 1]
    d4_h = 24 * A[:, 1] + 120 * hh * A[:, 2]
    # the 2n equations in blocks of two rows per knot over (m_j, k_j): block row 0 the
    # natural start (third and fourth derivatives of piece 0 vanish at its start), block row
    # j the C³ and C⁴ continuity at interior knot j, block row n − 1 the natural end — a
    # block-tridiagonal system  L_j X_{j−1} + D_j X_j + U_j X_{j+1} = B_j  (2 × 2 blocks)
    d0 = np.stack([d3_0, d4_0], 1)  # (n−1, 2, 6): at the start of each piece
    dh = np.stack([d3_h, d4_h], 1)  # at its end
    C = yy.shape[1]
    L, D, U = np.zeros((n, 2, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2, 2))
    B = np.zeros((n, 2, C))

    def y_terms(coef: np.ndarray, first: int) -> np.ndarray:  # coef (p, 2, 6), knots first..
        return (coef[:, :, 0, None] * yy[first:first + coef.shape[0], None, :]
                + coef[:, :, 3, None] * yy[first + 1:first + 1 + coef.shape[0], None, :])

    D[0], U[0], B[0] = d0[0, :, 1:3], d0[0, :, 4:6], -y_terms(d0[:1], 0)[0]
    L[1:-1] = dh[:-1, :, 1:3]
    D[1:-1] = dh[:-1, :, 4:6] - d0[1:, :, 1:3]
    U[1:-1] = -d0[1:, :, 4:6]
    B[1:-1] = -y_terms(dh[:-1], 0) + y_terms(d0[1:], 1)
    L[-1], D[-1], B[-1] = dh[-1, :, 1:3], dh[-1, :, 4:6], -y_terms(dh[-1:], n - 2)[0]
    # equilibrate: unknowns in the units of y/h̄ and y/h̄², rows by their largest entry
    hbar = float(np.mean(h))
    cols = np.array([hbar, hbar * hbar])
    L, D, U = L * cols, D * cols, U * cols
    rows = np.maximum(np.abs(L).max(axis=2), np.maximum(np.abs(D).max(axis=2),
                                                         np.abs(U).max(axis=2)))
    L, D, U, B = (L / rows[..., None], D / rows[..., None], U / rows[..., None],
                  B / rows[..., None])
    sol = _block_tridiagonal(L, D, U, B) * cols[None, :, None]  # (n, 2, C)
    sol = sol.reshape(2 * n, C)
    m, k = sol[0::2], sol[1::2]
    u = np.stack([yy[:-1], m[:-1], k[:-1], yy[1:], m[1:], k[1:]], 1)  # (n−1, 6, cols)
    a345 = np.einsum("pij,pjc->pic", A, u)
    c = np.empty((6, n - 1, yy.shape[1]))
    c[0], c[1], c[2] = yy[:-1], m[:-1], k[:-1] / 2.0
    c[3], c[4], c[5] = a345[:, 0], a345[:, 1], a345[:, 2]
    return _PiecewisePolynomial(x, c, y.shape[1:])
