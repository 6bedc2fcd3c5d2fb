"""Derivation: closed-form equations of motion with SymPy (seed 004, §3)."""

from symbio.mechanics.coordinates import COORDINATE_SETS
from symbio.mechanics.equations import (
    Equations,
    derive,
    derive_absolute,
    derive_joint,
    derive_natural,
)
from symbio.mechanics.muscles import MuscleGeometry, muscle_geometry
from symbio.mechanics.parameters import ModelSymbols, Parameter, ParameterSet

__all__ = [
    "COORDINATE_SETS",
    "Equations",
    "ModelSymbols",
    "MuscleGeometry",
    "Parameter",
    "ParameterSet",
    "derive",
    "derive_absolute",
    "derive_joint",
    "derive_natural",
    "muscle_geometry",
]
