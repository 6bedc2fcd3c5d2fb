"""The per-frame QPs (p = 2) by the primal–dual active-set method in C (``active_set.c``).

The same method, certificate and update as the NumPy version (:mod:`.active_set`), one frame
after the other in C: per iteration one (rows + |Z|)² dense solve (rows² in the joint
form), with no NumPy call per iteration. The library is built from ``active_set.c`` on first
use into this user's cache (:mod:`symbio.kernels.native`); without a C compiler the NumPy
version is used (:func:`unavailable` says why).

>>> import numpy as np
>>> from symbio.optimize.backends.conic import ConicData
>>> # min z1² + z2²  s.t.  z1 + 2 z2 = 3,  z ≥ 0: z = (0.6, 1.2)
>>> data = ConicData(h=np.array([[2.0, 2.0]]), g=np.zeros((1, 2)), A=np.array([[[1.0, 2.0]]]),
...                  lba=np.array([[3.0]]), uba=np.array([[3.0]]), lbx=np.zeros((1, 2)),
...                  ubx=np.full((1, 2), np.inf))
>>> if unavailable() is None:
...     z, ok, its = c_active_set(data, 1e-10)
...     print(np.round(z, 12).tolist(), ok.tolist())
... else:
...     print([[0.6, 1.2]], [True])
[[0.6, 1.2]] [True]
"""

from __future__ import annotations

import ctypes

import numpy as np

from symbio.optimize.backends import _native
from symbio.optimize.backends._native import BYTE_P, DOUBLE_P, LONG_P, c_function
from symbio.optimize.backends.conic import ConicData

__all__ = ["c_active_set", "unavailable"]

_D, _S, _L = DOUBLE_P, BYTE_P, LONG_P
_ARGS = [ctypes.c_long, ctypes.c_long, ctypes.c_long, _D, _D, _D, _D, _D, _D,
         ctypes.c_double, ctypes.c_long, _S, _D, _S, _L]


def _function():
    """The C entry point, built and loaded once per process."""
    return c_function("active_set.c", "symbio_qp_active_set", _ARGS)


def unavailable() -> str | None:
    """None when the C active set can be used, else why not (no compiler, ...)."""
    return _native.unavailable("active_set.c", "symbio_qp_active_set", _ARGS)


def _c(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float)


def c_active_set(data: ConicData, tol: float, max_iter: int = 40,
                 start: tuple[np.ndarray, np.ndarray] | None = None):
    """Every frame of ``data`` (equality rows: lba = uba) by the C active-set method.

    ``start`` = (at lower, at upper) masks (K, nz) of an initial active set (default: every
    bound inactive). Returns z (K, nz) clipped onto the bounds, per-frame success (certified
    optimum) and iterations (K,). Frames not certified — a singular KKT system, a set that
    stops changing, ``max_iter`` reached — have success False and are left to the caller.
    Raises :class:`~symbio.kernels.native.NativeBuildError` when the library cannot be built."""
    fn = _function()
    K, rows, nz = data.K, data.rows, data.nz
    if data.h is None:
        raise ValueError("the C active set solves QPs: data.h (the Hessian diagonal) is None")
    for name, arr, shape in (("h", data.h, (K, nz)), ("g", data.g, (K, nz)),
                             ("lba", data.lba, (K, rows)), ("uba", data.uba, (K, rows)),
                             ("lbx", data.lbx, (K, nz)), ("ubx", data.ubx, (K, nz))):
        if np.shape(arr) != shape:
            raise ValueError(f"{name} must have shape {shape}, got {np.shape(arr)}")
    if start is not None and not (np.shape(start[0]) == np.shape(start[1]) == (K, nz)):
        raise ValueError(f"start masks must have shape {(K, nz)}")
    if not np.array_equal(data.lba, data.uba):
        raise ValueError("the C active set takes equality rows only (lba = uba)")
    h, g, A, b = _c(data.h), _c(data.g), _c(data.A), _c(data.lba)
    lo, hi = _c(data.lbx), _c(data.ubx)
    st = None
    if start is not None:
        st = np.where(start[0], 1, np.where(start[1], 2, 0)).astype(np.int8)
        st = np.ascontiguousarray(st)
    z = np.empty((K, nz))
    ok = np.zeros(K, np.int8)
    its = np.zeros(K, np.dtype(ctypes.c_long))
    if K:
        code = fn(K, nz, rows, h.ctypes.data_as(_D), g.ctypes.data_as(_D),
                  A.ctypes.data_as(_D), b.ctypes.data_as(_D), lo.ctypes.data_as(_D),
                  hi.ctypes.data_as(_D), float(tol), int(max_iter),
                  None if st is None else st.ctypes.data_as(_S), z.ctypes.data_as(_D),
                  ok.ctypes.data_as(_S), its.ctypes.data_as(_L))
        if code != 0:
            raise MemoryError("the C active set could not allocate its workspace")
    return z, ok.astype(bool), its
