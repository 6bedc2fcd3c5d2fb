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
volume      Σ V_j σ_j^p,  V_j = A_j l_j       (A_j l_j)^(1/p)     Holmberg & Klarbring (2012)
minmax      max_j F_j / F_max,j               (LP, auxiliary t)   criterion IV
==========  ===============================  ==================  ============================

Power: the paper writes (F v)^p; for a lengthening muscle (v < 0) and non-integer or odd p
that is undefined or rewards negative work, so this module uses ``|F v|^p`` (identical where
v ≥ 0). Because F ≥ 0, ``|F v| = F |v|``, so p = 1 stays an LP with weights A |v| — no
non-smooth term. A muscle with v = 0 costs nothing (its weight is 0) and the optimum may then
be non-unique in that muscle (:meth:`Cost.undetermined` finds the frames where it is). The
``regularization`` ε adds ε v̄ to every |v| (v̄ the largest |v| of the motion): the weights
A (|v| + ε v̄) are then positive and the optimum unique, at a relative change of the cost of
order ε; ε = 0 (default) is eq. (24) as the paper writes it.

Volume: the stress of each muscle weighted by its volume V = A l (PCSA times a length of the
muscle: its path length at the model's reference posture, ``reference_length`` of the
problem). Splitting a muscle into k sub-muscles of PCSA A/k on the same path leaves the
cost of equal sub-muscle stresses, Σ (V/k) σ^p = V σ^p, unchanged, so the sum of the
sub-muscle forces equals the original muscle's force: the criterion does not depend on how a
muscle is decomposed (Holmberg & Klarbring 2012, "Muscle decomposition and recruitment
criteria influence muscle force estimates"; AnyBody's volume-weighted criterion). The
length is a constant of each muscle, as a volume is: the frames' path lengths would make the
weights vary with posture (and an effective path's length has an arbitrary offset).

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

COST_KINDS = ("stress", "force", "power", "relative", "volume", "minmax")


@dataclass(frozen=True)
class Cost:
    """A muscle-recruitment criterion. ``Cost("stress", p=2)`` is Crowninshield–Brand.

    >>> Cost("force", 1).is_linear, Cost("stress").is_linear, Cost("minmax").is_linear
    (True, False, True)
    """

    kind: str = "stress"
    p: float = 2.0
    #: power cost only: ε of the weights A (|v| + ε v̄) (0: eq. 24 as written)
    regularization: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in COST_KINDS:
            raise ValueError(f"unknown cost kind {self.kind!r}; expected one of {COST_KINDS}")
        p = float(self.p)
        if not np.isfinite(p) or p < 1.0:
            raise ValueError(f"p must be finite and >= 1 (convex costs), got {self.p!r}")
        object.__setattr__(self, "p", p)
        eps = float(self.regularization)
        if not np.isfinite(eps) or eps < 0:
            raise ValueError(f"regularization must be finite and >= 0, got {self.regularization!r}")
        if eps and self.kind != "power":
            raise ValueError("regularization applies to the power cost only")
        object.__setattr__(self, "regularization", eps)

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
        if self.kind == "minmax":
            return "minmax"
        reg = f" eps={self.regularization:g}" if self.regularization else ""
        return f"{self.kind} p={self.p:g}{reg}"

    # -- data --------------------------------------------------------------------------
    def check(self, problem) -> None:
        """Raise ValueError if the cost is not defined for ``problem``."""
        if self.kind == "power" and problem.velocity is None:
            raise ValueError("the power cost needs the shortening velocities (velocity=...)")
        if self.kind == "volume" and getattr(problem, "reference_length", None) is None:
            raise ValueError(
                "the volume cost needs every muscle's length (reference_length=...; from a "
                "model, every path must have a positive length at its reference_posture)"
            )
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
            speed = np.abs(problem.velocity)
            if self.regularization:
                speed = speed + self.regularization * float(np.max(speed, initial=0.0))
            return problem.pcsa * speed
        if self.kind == "volume":
            volume = problem.pcsa * problem.reference_length
            return np.broadcast_to(volume ** (1.0 / self.p), (K, m)).copy()  # J = Σ V σ^p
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

    def undetermined(self, problem, rtol: float = 1e-6) -> np.ndarray:
        """(K, m) mask: the muscles whose force the cost does not determine on each frame.

        A muscle is *free* on a frame when its weight is at most ``rtol`` × the largest
        weight of the problem (its force costs nothing; the power cost at v = 0 — or at
        v ~ 1e-16, the rounding of a velocity that is zero). The cost then
        leaves its force undetermined if the equations let it change with every costed
        muscle held: some (Δσ, Δλ) with Δσ on the free muscles only and Δσ_j ≠ 0 solves
        B Δσ (− Cᵀ Δλ) = 0 (a null vector of [B_free, M], M the multiplier columns, if
        any, with a non-zero component j). Bounds are not considered (a muscle held at a
        bound may still be fixed by it). Min–max: not separable, all False.

        >>> from symbio.optimize import JointProblem
        >>> pr = JointProblem(B=[[[1.0, 1.0, 1.0]]], tau=[[1.0]], pcsa=[1.0, 1.0, 1.0],
        ...                   sigma_min=0.0, sigma_max=9.0, velocity=[[1.0, 0.0, 0.0]])
        >>> Cost("power").undetermined(pr).tolist()   # m2, m3 cost nothing and can trade
        [[False, True, True]]
        >>> Cost("power", regularization=1e-3).undetermined(pr).any()
        np.False_
        """
        K, m = problem.n_frames, problem.n_muscles
        out = np.zeros((K, m), bool)
        if self.kind == "minmax":
            return out
        w = np.abs(self.weights(problem))
        top = float(w.max(initial=0.0))
        free = w <= rtol * (top if top > 0 else 1.0)
        A = problem.muscle_matrix
        M = problem.multiplier_matrix() if problem.n_multipliers else None
        for k in np.flatnonzero(free.any(axis=1)):
            cols = A[k][:, free[k]]
            if M is not None:
                cols = np.hstack([cols, M[k]])
            scale = np.abs(cols).max(initial=0.0)
            if scale == 0.0:
                out[k] = free[k]
                continue
            _, sv, vt = np.linalg.svd(cols / scale)
            rank = int(np.sum(sv > 1e-10 * max(cols.shape)))
            null = vt[rank:, : free[k].sum()]  # the free muscles' part of the null space
            out[k, free[k]] = np.linalg.norm(null, axis=0) > 1e-8
        return out
