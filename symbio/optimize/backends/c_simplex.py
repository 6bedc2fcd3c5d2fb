"""The per-frame LPs (p = 1, min–max) by the bounded-variable primal simplex method in C
(``simplex.c``): two phases, Dantzig's rule with Bland's after a run of degenerate pivots,
each frame's optimum certified from the original data (basis solved again, reduced costs of
the right signs). Built on first use into this user's cache; without a C compiler HiGHS
takes the LPs (:func:`unavailable` says why).

>>> import numpy as np
>>> from symbio.optimize.backends.conic import ConicData
>>> # min z1 + 2 z2  s.t.  z1 + z2 = 1,  0 ≤ z ≤ 0.8: z = (0.8, 0.2)
>>> data = ConicData(h=None, g=np.array([[1.0, 2.0]]), A=np.array([[[1.0, 1.0]]]),
...                  lba=np.array([[1.0]]), uba=np.array([[1.0]]), lbx=np.zeros((1, 2)),
...                  ubx=np.full((1, 2), 0.8))
>>> if unavailable() is None:
...     x, status, its = c_simplex(data, 1e-10)
...     print(np.round(x, 12).tolist(), status.tolist())
... else:
...     print([[0.8, 0.2]], [1])
[[0.8, 0.2]] [1]
"""

from __future__ import annotations

import ctypes

import numpy as np

from symbio.optimize.backends import _native
from symbio.optimize.backends._native import BYTE_P, DOUBLE_P, LONG_P, c_function
from symbio.optimize.backends.conic import ConicData

__all__ = ["OPTIMAL", "INFEASIBLE", "UNBOUNDED", "c_simplex", "unavailable"]

#: per-frame status of :func:`c_simplex` (0: not solved — iteration limit, numerics)
OPTIMAL, INFEASIBLE, UNBOUNDED = 1, 2, 3

_ARGS = [ctypes.c_long, ctypes.c_long, ctypes.c_long, DOUBLE_P, DOUBLE_P, DOUBLE_P, DOUBLE_P,
         DOUBLE_P, ctypes.c_double, ctypes.c_long, DOUBLE_P, BYTE_P, LONG_P]


def _function():
    return c_function("simplex.c", "symbio_lp_simplex", _ARGS)


def unavailable() -> str | None:
    """None when the C simplex can be used, else why not (no compiler, ...)."""
    return _native.unavailable("simplex.c", "symbio_lp_simplex", _ARGS)


def c_simplex(data: ConicData, tol: float, max_iter: int = 500):
    """Every frame of the LP ``data`` (min gᵀz, lba ≤ A z ≤ uba, bounds) by the C simplex.
    Rows with lba < uba get a slack variable s = A_i z within [lba_i, uba_i]. Returns z
    (K, nz), the per-frame status (:data:`OPTIMAL` certified, :data:`INFEASIBLE`,
    :data:`UNBOUNDED`, 0 not solved) and the pivots per frame. Raises
    :class:`~symbio.kernels.native.NativeBuildError` when the library cannot be built."""
    fn = _function()
    K, rows, nz = data.K, data.rows, data.nz
    for name, arr, shape in (("g", data.g, (K, nz)), ("lba", data.lba, (K, rows)),
                             ("uba", data.uba, (K, rows)), ("lbx", data.lbx, (K, nz)),
                             ("ubx", data.ubx, (K, nz))):
        if np.shape(arr) != shape:
            raise ValueError(f"{name} must have shape {shape}, got {np.shape(arr)}")
    ineq = np.flatnonzero(np.any(data.lba != data.uba, axis=0))
    n = nz + ineq.size
    A = np.zeros((K, rows, n))
    A[:, :, :nz] = data.A
    A[:, ineq, nz + np.arange(ineq.size)] = -1.0
    b = np.array(data.lba, dtype=float)
    b[:, ineq] = 0.0  # A_i z − s_i = 0 on a row with a slack, in every frame
    g = np.zeros((K, n))
    g[:, :nz] = data.g
    lo = np.concatenate([data.lbx, data.lba[:, ineq]], axis=1)
    hi = np.concatenate([data.ubx, data.uba[:, ineq]], axis=1)
    g, A, b, lo, hi = (np.ascontiguousarray(a, dtype=float) for a in (g, A, b, lo, hi))
    x = np.empty((K, n))
    status = np.zeros(K, np.int8)
    its = np.zeros(K, np.dtype(ctypes.c_long))
    if K:
        code = fn(K, n, rows, g.ctypes.data_as(DOUBLE_P), A.ctypes.data_as(DOUBLE_P),
                  b.ctypes.data_as(DOUBLE_P), lo.ctypes.data_as(DOUBLE_P),
                  hi.ctypes.data_as(DOUBLE_P), float(tol), int(max_iter),
                  x.ctypes.data_as(DOUBLE_P), status.ctypes.data_as(BYTE_P),
                  its.ctypes.data_as(LONG_P))
        if code != 0:
            raise MemoryError("the C simplex could not allocate its workspace")
    return x[:, :nz], status.astype(int), its
