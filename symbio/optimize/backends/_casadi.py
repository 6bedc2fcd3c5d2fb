"""The lazy ``casadi`` import and C-level stdout silencing, shared by the backends."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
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
    """Silence C-level stdout (qpOASES prints a banner when created)."""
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
