"""Matrix generator: the kernel functions of each coordinate set, as SymPy outputs over
named argument vectors — the first of the three codegen layers (PyDy-style: matrix
generator → language printers → wrappers).

Every kernel has the same signature in every target::

    name(q, qd, qdd, s, sigma, lam, p)   # only the arguments it uses, in this order

with ``s`` the support motion (x_S, y_S, ẋ_S, ẏ_S, ẍ_S, ÿ_S) — six values, ignored when
the support is fixed — and ``p`` the model parameters (defaults in the manifest).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from symbio.mechanics import Equations
from symbio.mechanics.recursive import recursive_inverse_dynamics

#: argument order of every kernel
ARGUMENT_ORDER = ("q", "qd", "qdd", "s", "sigma", "lam", "p")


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
    op_count: int = 0
    op_count_cse: int = 0
    meta: dict = field(default_factory=dict)


def argument_vectors(eq: Equations, params: list[sp.Symbol]) -> dict[str, list[sp.Symbol]]:
    """The argument vectors of ``eq``'s kernels."""
    sup = eq.support
    if sup.inputs:
        s = list(sup.r) + list(sup.rd) + list(sup.rdd)
    else:
        names = ("xS", "yS", "xS_d", "yS_d", "xS_dd", "yS_dd")
        s = [sp.Symbol(f"unused_{n}", real=True) for n in names]
    return {
        "q": list(eq.q),
        "qd": list(eq.qd),
        "qdd": list(eq.qdd),
        "s": s,
        "sigma": list(eq.sigma),
        "lam": list(eq.multipliers),
        "p": list(params),
    }


def _kernel(
    name: str, doc: str, vectors, uses: tuple[str, ...], outputs, coords, steps=None
) -> Kernel:
    args = {a: vectors[a] for a in ARGUMENT_ORDER if a in uses}
    return Kernel(
        name=name,
        doc=doc,
        args=args,
        outputs=outputs,
        coords=coords,
        intermediates=list(steps or []),
    )


def kernels_for(eq: Equations, params: list[sp.Symbol] | None = None) -> list[Kernel]:
    """The standard kernels of one coordinate set (see the module docstring)."""
    params = params if params is not None else eq.symbols.parameters.symbols
    v = argument_vectors(eq, params)
    c = eq.coords
    out: list[Kernel] = []

    def add(name, doc, uses, outputs, steps=None):
        out.append(_kernel(f"{c}_{name}", doc, v, uses, outputs, c, steps))

    steps: list = []
    if c in ("joint", "relative"):
        # O(n) Newton–Euler form; equal to M̄q̈ + d̄ − f̄_g (tested)
        steps, tau = recursive_inverse_dynamics(eq)
    else:
        tau = eq.inverse_dynamics()
    add("mass_matrix", "mass matrix (M̄ = DᵀMD, M̂ or M)", ("q", "p"), [Output("M", eq.mass_matrix)])
    add(
        "velocity_terms",
        "velocity terms d̄ = DᵀMγ (zero in the DAE forms)",
        ("q", "qd", "s", "p"),
        [Output("d", eq.velocity_terms)],
    )
    add(
        "gravity",
        "generalized gravity and external loads f_g",
        ("q", "p"),
        [Output("f_g", eq.gravity)],
    )
    add(
        "muscle_matrix",
        "muscle distribution matrix B (per unit stress, F = Aσ)",
        ("q", "s", "p"),
        [Output("B", eq.B)],
    )
    add(
        "inverse_dynamics",
        "M q̈ + d − f_g: the generalized force the muscles (and, in "
        "the DAE forms, the constraints) must provide",
        ("q", "qd", "qdd", "s", "p"),
        [Output("tau", tau)],
        steps,
    )
    outs = [Output("tau", tau), Output("B", eq.B)]
    if eq.constraints.shape[0]:
        outs.append(Output("C", eq.constraint_jacobian))
    add(
        "static_terms",
        "all the static-optimization problem needs for one frame: "
        "tau = Mq̈ + d − f_g, B (and C in the DAE forms); eq. (20)/(21)",
        ("q", "qd", "qdd", "s", "p"),
        outs,
        steps,
    )
    lengths = eq.muscle_lengths()
    add("muscle_lengths", "muscle lengths l", ("q", "s", "p"), [Output("l", lengths)])
    add(
        "muscle_velocities",
        "muscle shortening velocities v = −dl/dt (eq. 24)",
        ("q", "qd", "s", "p"),
        [Output("v", eq.muscle_velocities())],
    )
    joints = [j.name for j in eq.model.joints]
    arms = sp.Matrix([[g.moment_arms.get(j, 0) for g in eq.muscles] for j in joints])
    add(
        "moment_arms",
        f"signed moment arms −∂l/∂θ, rows joints {', '.join(joints)}",
        ("q", "s", "p"),
        [Output("r", arms)],
    )
    if eq.constraints.shape[0]:
        add(
            "constraints",
            "constraint residuals Φ",
            ("q", "s", "p"),
            [Output("Phi", eq.constraints)],
        )
        add(
            "constraint_jacobian",
            "constraint Jacobian C = ∂Φ/∂x",
            ("q", "s", "p"),
            [Output("C", eq.constraint_jacobian)],
        )
        add(
            "constraint_rhs",
            "right-hand side of C ẍ = rhs",
            ("q", "qd", "s", "p"),
            [Output("rhs", eq.constraint_rhs)],
        )
    reactions = sp.Matrix.vstack(
        *[eq.reactions[s.name] for s in eq.model.segments if s.name in eq.reactions]
    )
    uses = (
        ("q", "qd", "qdd", "s", "sigma", "lam", "p")
        if eq.multipliers
        else ("q", "qd", "qdd", "s", "sigma", "p")
    )
    add(
        "reactions",
        "force on each segment from its parent at its proximal joint "
        "(global x, y; rows per segment in model order)",
        uses,
        [Output("R", reactions)],
    )
    return out
