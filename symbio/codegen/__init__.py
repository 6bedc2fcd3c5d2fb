"""Emission: kernels in C, NumPy and CasADi from the derived equations (Jinja2)."""

from symbio.codegen.emit import TARGETS, CompileReport, compile_model
from symbio.codegen.functions import Kernel, Output, kernels_for
from symbio.codegen.printers import StraightLine, straight_line

__all__ = [
    "TARGETS",
    "CompileReport",
    "Kernel",
    "Output",
    "StraightLine",
    "compile_model",
    "kernels_for",
    "straight_line",
]
