"""Scalar functions and vector algebra over one scalar type: SymPy expressions for the
derivation, NumPy numbers or arrays (vectorized over frames) for checks and motions.

Geometry is written once against an :class:`Algebra` (../shared/DESIGN.md: "Geometry is
written once and serves checks, motion processing and derivation"). Vectors are tuples of
``dim`` scalars; the planar algebra (``dim = 2``) adds the rotation by +90° (``perp``), the
scalar cross product and a segment's axis at absolute angle φ (seed 004, eq. 3)::

      P ●───────▶ u = axis(φ) = ( sin φ, −cos φ)      ξ axis
        │
        ▼ perp(u) = ( cos φ,  sin φ)                    η axis
    point (ξ, η):  r = P + ξ u + η perp(u)

>>> [float(v) for v in NUMERIC.rotate(0.0, (1.0, 0.0))]
[0.0, -1.0]
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = ["NUMERIC", "Algebra", "symbolic"]


class Algebra:
    """Planar vector algebra over one scalar type."""

    dim = 2

    def __init__(
        self,
        name: str,
        sin: Callable,
        cos: Callable,
        sqrt: Callable,
        atan2: Callable,
        pi: Any,
    ) -> None:
        self.name = name
        self.sin, self.cos, self.sqrt, self.atan2, self.pi = sin, cos, sqrt, atan2, pi

    def __repr__(self) -> str:
        return f"Algebra({self.name!r})"

    # -- choices (conditional path points) -------------------------------------------------
    def within(self, x: Any, lo: float, hi: float) -> Any:
        """lo ≤ x ≤ hi (a condition)."""
        if self.name == "sympy":
            import sympy as sp

            return sp.And(x >= sp.Float(lo), x <= sp.Float(hi))
        return np.logical_and(np.asarray(x) >= lo, np.asarray(x) <= hi)

    def negate(self, c: Any) -> Any:
        if self.name == "sympy":
            import sympy as sp

            return sp.Not(c)
        return np.logical_not(c)

    def all_of(self, cs: Sequence) -> Any:
        if self.name == "sympy":
            import sympy as sp

            return sp.And(*cs)
        out = cs[0]
        for c in cs[1:]:
            out = np.logical_and(out, c)
        return out

    def where(self, c: Any, a: Any, b: Any) -> Any:
        """``a`` where the condition ``c`` holds, else ``b``."""
        if self.name == "sympy":
            import sympy as sp

            return sp.Piecewise((a, c), (b, True))
        return np.where(c, a, b)

    # -- vectors -------------------------------------------------------------------------
    def vector(self, *entries: Any) -> tuple:
        return tuple(entries)

    def zero(self) -> tuple:
        return (0,) * self.dim

    def add(self, a: Sequence, b: Sequence) -> tuple:
        return tuple(x + y for x, y in zip(a, b, strict=True))

    def sub(self, a: Sequence, b: Sequence) -> tuple:
        return tuple(x - y for x, y in zip(a, b, strict=True))

    def scale(self, k: Any, a: Sequence) -> tuple:
        return tuple(k * x for x in a)

    def dot(self, a: Sequence, b: Sequence) -> Any:
        return a[0] * b[0] + a[1] * b[1]

    def norm(self, a: Sequence) -> Any:
        return self.sqrt(self.dot(a, a))

    # -- planar --------------------------------------------------------------------------
    def perp(self, a: Sequence) -> tuple:
        """``a`` rotated by +90° (counter-clockwise): R a = (−a_y, a_x)."""
        return (-a[1], a[0])

    def cross(self, a: Sequence, b: Sequence) -> Any:
        """z-component of a × b."""
        return a[0] * b[1] - a[1] * b[0]

    def axis(self, phi: Any) -> tuple:
        """Unit ξ axis of a segment at absolute angle φ: (sin φ, −cos φ)."""
        return (self.sin(phi), -self.cos(phi))

    def local(self, u: Sequence, at: Sequence) -> tuple:
        """ξ u + η R u: the offset of the local point ``at`` = (ξ, η) in a frame of axis u."""
        xi, eta = at
        p = self.perp(u)
        return (xi * u[0] + eta * p[0], xi * u[1] + eta * p[1])

    def rotate(self, phi: Any, at: Sequence) -> tuple:
        """R(φ) a = (ξ sin φ + η cos φ, −ξ cos φ + η sin φ) — seed 004, eq. (3)."""
        return self.local(self.axis(phi), at)

    def angle_between(self, a: Sequence, b: Sequence) -> Any:
        """The angle from a to b, in (−π, π]."""
        return self.atan2(self.cross(a, b), self.dot(a, b))


NUMERIC = Algebra("numpy", np.sin, np.cos, np.sqrt, np.arctan2, math.pi)


@lru_cache(maxsize=1)
def symbolic() -> Algebra:
    """The SymPy algebra (SymPy is imported here, on first use)."""
    import sympy as sp

    return Algebra("sympy", sp.sin, sp.cos, sp.sqrt, sp.atan2, sp.pi)
