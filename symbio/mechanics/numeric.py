"""Direct numerical evaluation of derived expressions (SymPy lambdify): the reference
that emitted kernels are checked against, and a convenience for tests and studies."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from symbio.mechanics.equations import Equations


class Evaluator:
    """Evaluate expressions of ``eq`` at a state.

    A state gives ``q``, ``qd``, ``qdd`` (this set's coordinates), ``r``, ``rd``, ``rdd``
    (support, when prescribed), ``sigma`` (muscle stresses) and ``lam`` (multipliers);
    missing entries are zero. ``params`` overrides parameter values by symbol name.

    >>> from symbio.model import load_model
    >>> from symbio.mechanics import derive
    >>> ev = Evaluator(derive(load_model("models/upper_limb.toml"), "joint"))
    >>> ev(ev.eq.mass_matrix, q=[0.1, 0.5]).shape
    (2, 2)
    """

    def __init__(self, eq: Equations) -> None:
        self.eq = eq
        s = eq.support
        self.groups: dict[str, list[sp.Symbol]] = {
            "q": list(eq.q),
            "qd": list(eq.qd),
            "qdd": list(eq.qdd),
            "r": list(s.r) if s.inputs else [],
            "rd": list(s.rd) if s.inputs else [],
            "rdd": list(s.rdd) if s.inputs else [],
            "sigma": list(eq.sigma),
            "lam": list(eq.multipliers),
        }
        self.param_symbols = eq.symbols.parameters.symbols
        self.defaults = np.array(eq.symbols.parameters.values, dtype=float)
        self._cache: dict[sp.ImmutableMatrix, object] = {}

    def args(self) -> list[sp.Symbol]:
        out: list[sp.Symbol] = []
        for g in self.groups.values():
            out += g
        return out + self.param_symbols

    def compile(self, expr: sp.Matrix):
        """A NumPy function of (state..., parameters...), cached per expression."""
        key = sp.ImmutableMatrix(expr)
        if key not in self._cache:
            self._cache[key] = sp.lambdify(self.args(), key, modules="numpy", cse=True)
        return self._cache[key]

    def values(self, params: Mapping[str, float] | None = None, **state: Sequence[float]):
        vals: list[float] = []
        for name, syms in self.groups.items():
            v = np.zeros(len(syms)) if state.get(name) is None else np.asarray(state[name], float)
            if v.shape != (len(syms),):
                raise ValueError(f"{name}: expected {len(syms)} values, got shape {v.shape}")
            vals += list(v)
        p = self.defaults.copy()
        if params:
            names = [s.name for s in self.param_symbols]
            for k, v in params.items():
                p[names.index(k)] = v
        return vals + list(p)

    def __call__(self, expr: sp.Matrix, params: Mapping[str, float] | None = None, **state):
        f = self.compile(expr)
        return np.asarray(f(*self.values(params, **state)), dtype=float)
