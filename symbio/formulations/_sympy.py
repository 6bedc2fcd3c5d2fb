"""SymPy, imported on first use: the formulation modules hold both the derivation (SymPy)
and the runtime maps (NumPy), and a command that only runs compiled kernels must not pay
for importing SymPy."""

from __future__ import annotations

import importlib
from typing import Any


class _LazySympy:
    def __getattr__(self, name: str) -> Any:
        value = getattr(importlib.import_module("sympy"), name)
        setattr(self, name, value)  # found directly next time
        return value


#: ``sympy``, loaded when an attribute is first used
sp: Any = _LazySympy()
