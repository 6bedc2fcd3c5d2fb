"""The C entry points of symbio's own solvers (``active_set.c``, ``simplex.c`` in this
folder): each library built once per user from its source (:mod:`symbio.kernels.native`)
and loaded once per process."""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

from symbio.kernels.native import NativeBuildError, load_library

DOUBLE_P = ctypes.POINTER(ctypes.c_double)
BYTE_P = ctypes.POINTER(ctypes.c_byte)
LONG_P = ctypes.POINTER(ctypes.c_long)

#: the headers the C files include (part of each library's digest)
HEADERS = ("dense.h",)

_lock = threading.Lock()
_state: dict[str, object] = {}


def c_function(source: str, symbol: str, argtypes: list, restype=ctypes.c_int):
    """The function ``symbol`` of this folder's C file ``source`` (built and loaded on
    first use, then kept). Raises :class:`~symbio.kernels.native.NativeBuildError` when it
    cannot be built (tried again on the next call: no compiler is a quick answer, and a
    library another process was writing may be there by then)."""
    key = f"{source}:{symbol}"
    with _lock:
        if key not in _state:
            here = Path(__file__).parent
            lib = load_library(here / source, "symbio_" + Path(source).stem,
                               includes=[here / h for h in HEADERS])
            fn = getattr(lib, symbol)
            fn.argtypes = argtypes
            fn.restype = restype
            _state[key] = fn
    return _state[key]


def unavailable(source: str, symbol: str, argtypes: list) -> str | None:
    """None when :func:`c_function` can give the function, else why not."""
    try:
        c_function(source, symbol, argtypes)
    except NativeBuildError as exc:
        return str(exc)
    return None


def forget() -> None:
    """Forget what was loaded or refused (tests)."""
    with _lock:
        _state.clear()
