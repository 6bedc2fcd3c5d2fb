"""Model constants as SymPy symbols, with their key paths, SI defaults and units.

Every constant of a model (masses, lengths, inertias, centres of mass, PCSA, point
coordinates, moment-arm coefficients, joint locations, gravity, stress bounds) becomes a
symbol during derivation, so the emitted kernels take it as a runtime parameter and a
sensitivity study changes parameters, not code (../shared/DESIGN.md, "Kernels"). Which
constants exist, their names, keys and order are defined once, in
:class:`symbio.geometry.constants.ModelConstants`; here each becomes a symbol.

Each :class:`Parameter` records the document key path it came from (the path
:func:`symbio.model.set_parameter` accepts), its SI value and unit.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from symbio.formulations._sympy import sp
from symbio.geometry.constants import ModelConstants
from symbio.model import Model

__all__ = ["ModelSymbols", "Parameter", "ParameterSet"]


@dataclass(frozen=True)
class Parameter:
    """One model constant: ``symbol`` in the equations, ``key`` in the model document,
    ``value`` in SI ``unit``."""

    symbol: Any
    key: str
    value: float
    unit: str
    description: str = ""

    @property
    def name(self) -> str:
        return self.symbol.name


class ParameterSet:
    """Ordered collection of :class:`Parameter`, addressable by symbol name or key."""

    def __init__(self) -> None:
        self._items: dict[str, Parameter] = {}

    def add(self, name: str, key: str, value: float, unit: str, description: str = "") -> Any:
        if name in self._items:
            raise ValueError(f"duplicate parameter symbol {name!r} ({key})")
        sym = sp.Symbol(name, real=True)
        self._items[name] = Parameter(sym, key, float(value), unit, description)
        return sym

    def __iter__(self):
        return iter(self._items.values())

    def __len__(self) -> int:
        return len(self._items)

    def __getitem__(self, name: str) -> Parameter:
        return self._items[name]

    def __contains__(self, name: object) -> bool:
        return name in self._items

    @property
    def symbols(self) -> list:
        return [p.symbol for p in self]

    @property
    def values(self) -> list[float]:
        return [p.value for p in self]

    def by_key(self, key: str) -> Parameter:
        for p in self:
            if p.key == key:
                return p
        raise KeyError(key)

    def defaults(self) -> dict:
        """Substitution dictionary symbol → SI default value."""
        return {p.symbol: p.value for p in self}


class ModelSymbols(ModelConstants):
    """All constants of a model as symbols, built once per derivation; ``parameters``
    holds them in order with their keys, defaults and units.

    >>> from symbio.model import load_model
    >>> s = ModelSymbols(load_model("upper_limb"))
    >>> s.segments["S1"].m, s.parameters["S1_m"].value
    (S1_m, 3.2)
    """

    def __init__(self, model: Model) -> None:
        self.parameters = ParameterSet()
        super().__init__(model, self.parameters.add)
