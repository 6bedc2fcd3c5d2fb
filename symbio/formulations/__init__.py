"""Formulations (stage 3 of the pipeline): closed-form equations of motion in several
coordinate sets from one model (SymPy, seed 004 §3), and each set's map from a motion to
its coordinates, its static-optimization equations and its reactions (NumPy).

A coordinate set is a :class:`~symbio.formulations.base.Formulation` class in its own
module of :mod:`symbio.formulations.sets`; every module there is found here, so adding a
set is adding one module. This registry is the one place a set's name becomes its class:

>>> names()
('absolute_angles', 'joint_angles', 'natural', 'absolute', 'matrix_r')
>>> formulation_class("joint").name   # the old spelling of absolute angles
'absolute_angles'
>>> from symbio.model import load_model
>>> eq = formulation("absolute_angles", load_model("upper_limb")).derive()
>>> eq.mass_matrix.shape, eq.B.shape
((2, 2), (2, 8))
"""

from __future__ import annotations

import importlib
import pkgutil

from symbio.formulations import sets as _sets
from symbio.formulations.base import (
    ConstrainedEquations,
    Equations,
    Formulation,
    FrameEquations,
    KernelSpec,
    ProjectedEquations,
)
from symbio.formulations.parameters import ModelSymbols, Parameter, ParameterSet
from symbio.model import Model

__all__ = [
    "ConstrainedEquations",
    "Equations",
    "Formulation",
    "FrameEquations",
    "KernelSpec",
    "ModelSymbols",
    "Parameter",
    "ParameterSet",
    "ProjectedEquations",
    "derive",
    "formulation",
    "formulation_class",
    "names",
    "select",
    "spellings",
]


def _discover() -> dict[str, type[Formulation]]:
    found: dict[str, type[Formulation]] = {}
    for info in pkgutil.iter_modules(_sets.__path__):
        module = importlib.import_module(f"{_sets.__name__}.{info.name}")
        for obj in vars(module).values():
            if (
                isinstance(obj, type)
                and issubclass(obj, Formulation)
                and obj.__module__ == module.__name__
                and isinstance(obj.__dict__.get("name"), str)
            ):
                found[obj.name] = obj
    return dict(sorted(found.items(), key=lambda kv: (kv[1].order, kv[0])))


FORMULATIONS: dict[str, type[Formulation]] = _discover()
_ALIASES: dict[str, str] = {a: c.name for c in FORMULATIONS.values() for a in c.aliases}


def names() -> tuple[str, ...]:
    """The coordinate sets, in their order."""
    return tuple(FORMULATIONS)


def spellings() -> tuple[str, ...]:
    """Every accepted name: the sets' names and their aliases."""
    return names() + tuple(_ALIASES)


def canonical(name: str) -> str:
    """The set's name for ``name`` or one of its aliases (ValueError otherwise)."""
    if name in FORMULATIONS:
        return name
    if name in _ALIASES:
        return _ALIASES[name]
    described = ", ".join(
        n + (f" (or {', '.join(c.aliases)})" if c.aliases else "") for n, c in FORMULATIONS.items()
    )
    raise ValueError(f"unknown coordinate set {name!r}; expected one of {described}")


def select(spec: str) -> list[str]:
    """The sets of a comma-separated list of names or aliases, or ``"all"``."""
    if spec.strip() == "all":
        return list(names())
    chosen = [canonical(s.strip()) for s in spec.split(",") if s.strip()]
    if not chosen:
        raise ValueError(f"no coordinate set in {spec!r}")
    return list(dict.fromkeys(chosen))


def formulation_class(name: str) -> type[Formulation]:
    """The formulation class of a coordinate set (by name or alias)."""
    return FORMULATIONS[canonical(name)]


def formulation(name: str | Formulation, model: Model) -> Formulation:
    """The formulation of ``model`` in a coordinate set (a name, an alias, or a
    formulation whose model is replaced)."""
    if isinstance(name, Formulation):
        return type(name)(model)
    return formulation_class(name)(model)


def derive(model: Model, coords: str = "absolute_angles", **kwargs) -> Equations:
    """The equations of ``model`` in coordinate set ``coords`` (name or alias)."""
    return formulation(coords, model).derive(**kwargs)
