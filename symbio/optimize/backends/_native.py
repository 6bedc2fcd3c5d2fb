"""The C entry points of symbio's own solvers (``active_set.c``, ``simplex.c`` in this
folder): each library built once per user from its source (:mod:`symbio.kernels.native`)
and loaded once per process, or the reason it cannot be, remembered."""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

from symbio.kernels.native import NativeBuildError, load_library

DOUBLE_P = ctypes.POINTER(ctypes.c_double)
BYTE_P = ctypes.POINTER(ctypes.c_byte)
LONG_P = ctypes.POINTER(ctypes.c_long)

_lock = threading.Lock()
_state: dict[str, object] = {}


def c_function(source: str, symbol: str, argtypes: list, restype=ctypes.c_int):
    """The function ``symbol`` of this folder's C file ``source`` (built and loaded on
    first use). Raises :class:`~symbio.kernels.native.NativeBuildError` when it cannot be
    built, the same error again on later calls without trying again."""
    key = f"{source}:{symbol}"
    with _lock:
        if key not in _state:
            try:
                lib = load_library(Path(__file__).with_name(source),
                                   "symbio_" + Path(source).stem)
                fn = getattr(lib, symbol)
                fn.argtypes = argtypes
                fn.restype = restype
                _state[key] = fn
            except NativeBuildError as exc:
                _state[key] = exc
    found = _state[key]
    if isinstance(found, NativeBuildError):
        raise NativeBuildError(str(found))
    return found


def forget() -> None:
    """Forget what was loaded or refused (tests)."""
    with _lock:
        _state.clear()
