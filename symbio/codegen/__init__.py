"""Emission: kernels in C, NumPy and CasADi from the derived equations (Jinja2).

Three layers, as in PyDy's codegen: the matrix generator (:mod:`~symbio.codegen.functions`,
the kernel functions of each formulation), the language printers
(:mod:`~symbio.codegen.printers`, CSE'd straight-line code) and the wrappers
(:mod:`~symbio.codegen.emit`, the templates rendered into a package). The heavy modules
(SymPy) load on first use.
"""

from __future__ import annotations

import importlib

from symbio.codegen.options import C_FLAGS, TARGETS

_LAZY = {
    "CompileReport": "symbio.codegen.emit",
    "compile_model": "symbio.codegen.emit",
    "Kernel": "symbio.codegen.functions",
    "Output": "symbio.codegen.functions",
    "kernels_for": "symbio.codegen.functions",
    "StraightLine": "symbio.codegen.printers",
    "straight_line": "symbio.codegen.printers",
}

__all__ = ["C_FLAGS", "TARGETS", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'symbio.codegen' has no attribute {name!r}")
