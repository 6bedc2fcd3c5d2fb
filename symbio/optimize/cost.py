"""Cost functions of the muscle-sharing problem (seed 004 eqs. 22–24; seed 001 criteria I–IV).

Every cost except min–max is separable, ``J(σ) = Σ_j (w_kj σ_j)^p`` with a per-frame,
per-muscle weight w ≥ 0:

==========  ===============================  ==================  ============================
kind        J                                 w                   source
==========  ===============================  ==================  ============================
stress      Σ σ_j^p                           1                   eq. (22), criterion III
force       Σ F_j^p = Σ (A_j σ_j)^p           A_j                 eq. (23), criterion I
power       Σ |F_j v_j|^p                     A_j |v_kj|          eq. (24)
relative    Σ (F_j / F_max,j)^p               1 / σ_max,kj        criterion II (F₀ = F_max)
minmax      max_j F_j / F_max,j               (LP, auxiliary t)   criterion IV
==========  ===============================  ==================  ============================

Power: the paper writes (F v)^p; for a lengthening muscle (v < 0) and non-integer or odd p
that is undefined or rewards negative work, so this module uses ``|F v|^p`` (identical where
v ≥ 0). Because F ≥ 0, ``|F v| = F |v|``, so p = 1 stays an LP with weights A |v| — no
non-smooth term. A muscle with v = 0 costs nothing (its weight is 0) and the optimum may then
be non-unique in that muscle.

Min–max: F/F_max = σ/σ_max, so the criterion is ``min t  s.t.  σ_j/σ_max,j ≤ t``, an LP. Only
t is unique in general; muscles below the maximum may take any value that keeps the
equations satisfied (the solvers return a vertex).

All costs need σ ≥ 0 (σ_min ≥ 0) except even integer p, where σ^p is smooth and convex for
either sign, and min–max; p must be ≥ 1 (convexity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Cost", "COST_KINDS"]

COST_KINDS = ("stress", "force", "power", "relative", "minmax")


@dataclass(frozen=True)
class Cost:
    """A muscle-recruitment criterion. ``Cost("stress", p=2)`` is Crowninshield–Brand.

    >>> Cost("force", 1).is_linear, Cost("stress").is_linear, Cost("minmax").is_linear
    (True, False, True)
    """

    kind: str = "stress"
    p: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in COST_KINDS:
            raise ValueError(f"unknown cost kind {self.kind!r}; expected one of {COST_KINDS}")
        p = float(self.p)
        if not np.isfinite(p) or p < 1.0:
            raise ValueError(f"p must be finite and >= 1 (convex costs), got {self.p!r}")
        object.__setattr__(self, "p", p)

    # -- classification ----------------------------------------------------------------
    @property
    def is_linear(self) -> bool:
        """True for the LP criteria: p = 1 and min–max."""
        return self.kind == "minmax" or self.p == 1.0

    @property
    def is_quadratic(self) -> bool:
        return self.kind != "minmax" and self.p == 2.0

    @property
    def even_integer_p(self) -> bool:
        return self.p == round(self.p) and int(round(self.p)) % 2 == 0

    def label(self) -> str:
        return "minmax" if self.kind == "minmax" else f"{self.kind} p={self.p:g}"

    # -- data --------------------------------------------------------------------------
    def check(self, problem) -> None:
        """Raise ValueError if the cost is not defined for ``problem``."""
        if self.kind == "power" and problem.velocity is None:
            raise ValueError("the power cost needs the shortening velocities (velocity=...)")
        if self.kind in ("relative", "minmax") and not np.all(np.isfinite(problem.sigma_max)):
            raise ValueError(f"the {self.kind} cost needs finite sigma_max (F_max = A σ_max)")
        if self.kind in ("relative", "minmax") and np.any(problem.sigma_max <= 0):
            raise ValueError(f"the {self.kind} cost needs sigma_max > 0")
        if self.kind != "minmax" and not self.even_integer_p and np.any(problem.sigma_min < 0):
            raise ValueError(
                f"{self.label()} needs sigma_min >= 0 (σ^p is only convex and defined for "
                "negative σ when p is an even integer)"
            )

    def weights(self, problem) -> np.ndarray:
        """w (K, m) with J = Σ_j (w_kj σ_kj)^p; for min–max, 1/σ_max (J = max_j w σ)."""
        K, m = problem.n_frames, problem.n_muscles
        if self.kind == "stress":
            return np.ones((K, m))
        if self.kind == "force":
            return np.broadcast_to(problem.pcsa, (K, m)).copy()
        if self.kind == "power":
            return problem.pcsa * np.abs(problem.velocity)
        return 1.0 / problem.sigma_max  # relative, minmax

    def value(self, problem, sigma: np.ndarray) -> np.ndarray:
        """J per frame (K,), in physical units (Pa^p, N^p, W^p, 1)."""
        sigma = np.asarray(sigma, dtype=float)
        w = self.weights(problem)
        if self.kind == "minmax":
            return np.max(w * sigma, axis=1)
        return np.sum(np.abs(w * sigma) ** self.p, axis=1)

    def gradient(self, problem, sigma: np.ndarray) -> np.ndarray:
        """∂J/∂σ (K, m) for the separable costs (not defined for min–max)."""
        if self.kind == "minmax":
            raise ValueError("min–max has no gradient; it is handled as an LP")
        sigma = np.asarray(sigma, dtype=float)
        w = self.weights(problem)
        p = self.p
        if p == 1.0:
            return w.copy()  # σ ≥ 0 is enforced for p = 1 (see check)
        return p * w**p * np.abs(sigma) ** (p - 1.0) * np.sign(sigma)
