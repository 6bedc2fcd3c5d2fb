"""Emission options that later stages need without loading the code generator."""

from __future__ import annotations

#: the emission targets: C (batched, with a ctypes wrapper), NumPy ("python"), CasADi
TARGETS = ("c", "python", "casadi")

#: flags of the C library build (part of the kernel cache key)
C_FLAGS = ("-O2",)


class PackageFolderError(ValueError):
    """The output folder of a compile exists and is not a symbio kernel package."""
