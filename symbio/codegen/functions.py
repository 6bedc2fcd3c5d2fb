"""Matrix generator: the kernel functions of each coordinate set, as SymPy outputs over
named argument vectors — the first of the three codegen layers (PyDy-style: matrix
generator → language printers → wrappers). Which matrices a set's kernels compute is the
formulation's (:meth:`symbio.formulations.Formulation.kernel_specs`); here they get their
arguments.

Every kernel has the same signature in every target::

    name(q, qd, qdd, s, sigma, lam, params)   # only the arguments it uses, in this order

with ``s`` the support motion (x_S, y_S, ẋ_S, ẏ_S, ẍ_S, ÿ_S) — six values, ignored when
the support is fixed — and ``params`` the model parameters (defaults in the manifest).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from symbio.formulations import Equations
from symbio.formulations.base import SUPPORT_INPUTS

#: argument order of every kernel
ARGUMENT_ORDER = ("q", "qd", "qdd", "s", "sigma", "lam", "params")


@dataclass
class Output:
    """One output of a kernel: a matrix (column vectors are (k, 1))."""

    name: str
    matrix: sp.Matrix

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.matrix.shape)  # type: ignore[return-value]


@dataclass
class Kernel:
    """A kernel function: named argument vectors and outputs."""

    name: str
    doc: str
    args: dict[str, list[sp.Symbol]]
    outputs: list[Output]
    coords: str = ""
    #: assignments to intermediate symbols evaluated before the outputs (structured forms)
    intermediates: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    #: output name → the expanded expression it must equal (made when called; tests)
    references: dict = field(default_factory=dict)
    #: output name → the kernel (full name) whose program computes the same output
    parts: dict[str, str] = field(default_factory=dict)
    op_count: int = 0
    op_count_cse: int = 0


def argument_vectors(eq: Equations, params: list[sp.Symbol]) -> dict[str, list[sp.Symbol]]:
    """The argument vectors of ``eq``'s kernels."""
    sup = eq.support
    if sup.inputs:
        s = list(sup.r) + list(sup.rd) + list(sup.rdd)
    else:
        s = [sp.Symbol(f"unused_{n}", real=True) for n in SUPPORT_INPUTS]
    s += [x for e in sup.loads for x in e.symbols]  # the external loads' inputs
    return {
        "q": list(eq.q),
        "qd": list(eq.qd),
        "qdd": list(eq.qdd),
        "s": s,
        "sigma": list(eq.sigma),
        "lam": list(eq.multipliers),
        "params": list(params),
    }


def kernels_for(eq: Equations, params: list[sp.Symbol] | None = None) -> list[Kernel]:
    """The kernels of ``eq``'s coordinate set, named ``<set>_<kernel>``."""
    params = params if params is not None else eq.symbols.parameters.symbols
    vectors = argument_vectors(eq, params)
    name = eq.formulation.name
    return [
        Kernel(
            name=f"{name}_{spec.name}",
            doc=spec.doc,
            args={a: vectors[a] for a in ARGUMENT_ORDER if a in spec.uses},
            outputs=[Output(o, sp.Matrix(m)) for o, m in spec.outputs],
            coords=name,
            intermediates=list(spec.intermediates),
            references=dict(spec.references),
            parts={o: f"{name}_{k}" for o, k in spec.parts.items()},
        )
        for spec in eq.formulation.kernel_specs(eq)
    ]
