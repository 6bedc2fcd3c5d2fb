"""Direct numerical evaluation of derived expressions (SymPy lambdify): the reference
that emitted kernels are checked against, and a convenience for tests and studies."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from symbio.formulations.base import Equations
from symbio.model.functions import lower_splines


class Evaluator:
    """Evaluate expressions of ``eq`` at a state.

    A state gives ``q``, ``qd``, ``qdd`` (this set's coordinates), ``r``, ``rd``, ``rdd``
    (support, when prescribed), ``sigma`` (muscle stresses) and ``lam`` (multipliers);
    missing entries are zero. ``params`` overrides parameter values by symbol name.

    >>> from symbio.model import load_model
    >>> from symbio.formulations import derive
    >>> ev = Evaluator(derive(load_model("upper_limb"), "absolute_angles"))
    >>> ev(ev.eq.mass_matrix, q=[0.1, 0.5]).shape
    (2, 2)
    """

    def __init__(self, eq: Equations, cse: bool = True) -> None:
        self.eq = eq
        self.cse = cse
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
            self._cache[key] = sp.lambdify(self.args(), lower_splines(key), modules="numpy",
                                           cse=self.cse)
        return self._cache[key]

    def batch(self, expr: sp.Matrix, params=None, **state) -> np.ndarray:
        """Evaluate at N states at once: each state entry is an (N, k) array; returns
        (N, rows, cols). Parameters are shared (``params`` overrides by name)."""
        flat = sp.ImmutableMatrix(expr).reshape(1, expr.shape[0] * expr.shape[1])
        key = ("batch", flat)
        if key not in self._cache:
            self._cache[key] = sp.lambdify(self.args(), [lower_splines(e) for e in flat],
                                           modules="numpy", cse=self.cse)
        n = max(np.asarray(v).shape[0] for v in state.values() if v is not None)
        cols: list = []
        for name, syms in self.groups.items():
            v = state.get(name)
            arr = np.zeros((n, len(syms))) if v is None else np.asarray(v, float)
            if arr.shape != (n, len(syms)):
                raise ValueError(f"{name}: expected shape {(n, len(syms))}, got {arr.shape}")
            cols += list(arr.T)
        p = self.defaults.copy()
        if params:
            names = [s.name for s in self.param_symbols]
            for k, v in params.items():
                p[names.index(k)] = v
        entries = self._cache[key](*cols, *p)
        out = np.empty((n, len(entries)))
        for i, e in enumerate(entries):
            out[:, i] = np.broadcast_to(np.asarray(e, dtype=float), (n,))
        return out.reshape(n, expr.shape[0], expr.shape[1])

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
