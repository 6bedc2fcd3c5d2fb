"""The lazy ``casadi`` import, per-thread solver caches and quiet solver construction.

Thread safety. A CasADi solver (``casadi.Function``) must not be called from two threads at
once: its Python calls share one memory block (``stats()`` reads it), and a shared IPOPT
solver called concurrently crashes the process. Every solver cache is therefore per thread
(:func:`per_thread_cache`): a thread builds its own instances and no lock is needed around
solves. Constructions hold one process-wide lock (:func:`building`), which is also the only
place where C-level stdout is silenced — qpOASES prints a banner whenever an instance is
created, whatever its ``printLevel``; solves themselves are silenced by solver options.
"""

from __future__ import annotations

import contextlib
import functools
import os
import sys
import threading
from collections.abc import Callable, Iterator
from typing import Any


class _LazyCasadi:
    """``casadi`` imported on first use: importing symbio.optimize (problems, costs, the
    pseudoinverse) must not load CasADi, which cannot share a process with ``opensim``
    (DESIGN.md). On first attribute access the module's global ``ca`` is replaced by
    ``casadi`` itself."""

    def __init__(self, namespace: dict[str, Any]):
        self._namespace = namespace

    def __getattr__(self, name):
        import casadi

        self._namespace["ca"] = casadi
        return getattr(casadi, name)


def lazy_casadi(namespace: dict[str, Any]) -> Any:
    """``ca = lazy_casadi(globals())``: a module's ``ca``, importing casadi on first use."""
    return _LazyCasadi(namespace)


ca = lazy_casadi(globals())


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Silence C-level stdout (file descriptor 1) for the duration. Not thread-safe on its
    own (it swaps a process-wide descriptor): use it through :func:`building` only."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, ValueError, OSError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


#: Held while a solver is constructed (re-entrant: a mapped solver builds its single one).
_BUILD_LOCK = threading.RLock()


@contextlib.contextmanager
def building(quiet: bool = False) -> Iterator[None]:
    """Context of every solver construction: one at a time in the process and, with
    ``quiet`` (qpOASES-based solvers), C-level stdout sent to /dev/null meanwhile. While a
    quiet construction runs (rare: solvers are cached), anything another thread writes to
    stdout is lost; solves never print, so only user output can be affected."""
    with _BUILD_LOCK:
        if quiet:
            with quiet_stdout():
                yield
        else:
            yield


class _PerThreadCache:
    """``functools.lru_cache(maxsize)`` of ``build``, one cache per thread; ``__wrapped__``
    is ``build`` itself (an uncached instance) and ``cache_clear`` forgets the calling
    thread's entries."""

    def __init__(self, build: Callable, maxsize: int):
        functools.update_wrapper(self, build)
        self._maxsize = maxsize
        self._local = threading.local()

    def _cache(self):
        cache = getattr(self._local, "cache", None)
        if cache is None:
            cache = self._local.cache = functools.lru_cache(maxsize=self._maxsize)(
                self.__wrapped__)
        return cache

    def __call__(self, *args):
        return self._cache()(*args)

    def cache_clear(self) -> None:
        self._cache().cache_clear()


def per_thread_cache(maxsize: int) -> Callable[[Callable], _PerThreadCache]:
    """Decorator: cache a solver builder per thread (see the module docstring)."""

    def decorate(build: Callable) -> _PerThreadCache:
        return _PerThreadCache(build, maxsize)

    return decorate
