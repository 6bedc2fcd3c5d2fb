"""Plain-text and LaTeX listings of derived equations (``symbio equations``)."""

from __future__ import annotations

import sympy as sp

from symbio.formulations.base import Equations


def format_equations(eq: Equations, latex: bool = False, only: list[str] | None = None) -> str:
    """Every named matrix of ``eq``, one non-zero entry per line, with a header that
    lists the coordinates, inputs and parameters."""
    lines = [
        f"% model {eq.model.name}, coordinates: {eq.name}"
        if latex
        else f"# model {eq.model.name}, coordinates: {eq.name}",
    ]
    c = "%" if latex else "#"
    lines += [f"{c} {label}: {text}" for label, text in eq.describe()]
    lines.append(
        f"{c} parameters: "
        + ", ".join(f"{p.name}={p.value:g} {p.unit}" for p in eq.symbols.parameters)
    )
    mats = eq.matrices()
    if only:
        unknown = [k for k in only if k not in mats]
        if unknown:
            raise ValueError(
                f"no matrix {', '.join(unknown)} in {eq.name} coordinates; "
                f"available: {', '.join(mats)}"
            )
        mats = {k: mats[k] for k in only}
    for name, mat in mats.items():
        lines.append("")
        lines.append(f"{c} {name}: {mat.shape[0]} x {mat.shape[1]}")
        for i in range(mat.shape[0]):
            for j in range(mat.shape[1]):
                e = mat[i, j]
                if e == 0:
                    continue
                if latex:
                    lines.append(f"{name}_{{{i + 1},{j + 1}}} = {sp.latex(e)} \\\\")
                else:
                    lines.append(f"{name}[{i},{j}] = {sp.sstr(e)}")
    return "\n".join(lines)
