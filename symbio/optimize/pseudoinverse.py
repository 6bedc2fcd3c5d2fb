"""Pseudoinverse method, eq. (25), with a post-processing step that enforces the bounds.

Without bounds, σ = B̄ᵀ(B̄B̄ᵀ)⁻¹τ is the minimiser of Σσ² subject to B̄σ = τ (the p = 2 stress
solution; for a weighted cost Σ(w σ)² it is σ = W⁻¹B̄ᵀ(B̄W⁻¹B̄ᵀ)⁻¹τ, W = diag(w²)). It may give
negative or too large stresses, so (as in the paper's reference [26]) the result is
post-processed: muscles that violate a bound are clipped to it and removed from the free set,
and the remaining τ − B̄_fixed σ_fixed is redistributed over the free muscles by the
(weighted) pseudoinverse of their columns; repeat until no free muscle violates a bound.

This greedy procedure — the paper's, ``release=False`` — never releases a clipped muscle, so
where a bound is active its result is in general *not* the QP optimum (the QP may keep the
muscle free and move others), and it may run out of free muscles on a frame that is
feasible. With ``release=True`` a clipped muscle is released again when its bound multiplier
has the wrong sign — the bound does not hold the optimum there —, until the free muscles are
within their bounds and every clipped one is held by its bound (the KKT conditions of the
p = 2 problem): that result *is* the QP optimum (a primal–dual active-set method). Frames
where it ends with a residual are checked with the phase-1 LP: "infeasible" if no σ within
the bounds satisfies the equations, "failed" if the problem is feasible but the heuristic
did not find a point.
On frames where no bound is active it equals the p = 2 QP exactly.
"""

from __future__ import annotations

import time as _time
from dataclasses import dataclass

import numpy as np

from symbio.optimize._standard import standardize
from symbio.optimize.cost import Cost
from symbio.optimize.problem import JointProblem
from symbio.optimize.solution import Solution
from symbio.optimize.static import ACTIVE_TOL, StaticOptimization

__all__ = ["PseudoInverse", "pseudoinverse"]


@dataclass
class PseudoInverse:
    """Eq. (25) + bound post-processing, vectorised over frames.

    Parameters
    ----------
    cost : Cost
        A p = 2 separable cost; its weights define the metric (stress: plain Moore–Penrose).
    bounds : bool
        Apply the post-processing (False: the raw eq. 25, statuses ignore the bounds).
    release : bool
        Release clipped muscles whose bound does not hold the optimum (exact: the p = 2
        optimum); False (default) is the paper's one-way clipping.
    feasibility_tol : float
        Relative residual / bound tolerance, as in :class:`StaticOptimization`.
    """

    cost: Cost = None  # type: ignore[assignment]
    bounds: bool = True
    feasibility_tol: float = 1e-8
    release: bool = False

    def __post_init__(self) -> None:
        if self.cost is None:
            self.cost = Cost("stress", 2.0)
        if not self.cost.is_quadratic:
            raise ValueError("the pseudoinverse method corresponds to a p = 2 cost")

    def solve(self, problem: JointProblem) -> Solution:
        if not isinstance(problem, JointProblem):
            raise TypeError("the pseudoinverse method (eq. 25) is defined for the joint form")
        t0 = _time.perf_counter()
        B, tau = problem.B, problem.tau
        K, n, m = B.shape
        w = self.cost.weights(problem)
        if np.any(w <= 0):
            raise ValueError("the weighted pseudoinverse needs positive cost weights")
        Wi = 1.0 / w**2
        lo, hi = problem.sigma_min, problem.sigma_max
        std = standardize(problem, Cost("stress", 2.0), None)
        btol = self.feasibility_tol * std.s
        free = np.ones((K, m), bool)
        fixed = np.zeros((K, m))
        its = np.zeros(K, int)
        sigma = np.zeros((K, m))
        at_lo = np.zeros((K, m), bool)  # clipped muscles, at which bound
        mu_tol = btol / Wi  # multipliers of the bounds are in units of σ/W⁻¹
        for _ in range(4 * m + 4 if self.release else m + 1):
            rhs = tau - np.einsum("kim,km->ki", B, np.where(free, 0.0, fixed))
            Bf = B * free[:, None, :]
            M = np.einsum("kim,km,kjm->kij", Bf, Wi, Bf)
            y = np.einsum("kij,kj->ki", np.linalg.pinv(M), rhs)
            sigma = np.where(free, Wi * np.einsum("kim,ki->km", Bf, y), fixed)
            if not self.bounds:
                break
            v_lo = free & (sigma < lo - btol)
            v_hi = free & (sigma > hi + btol)
            viol = v_lo | v_hi
            release = np.zeros((K, m), bool)
            if self.release:
                # where the free muscles meet the equations: stationarity of min ½Σσ²/W⁻¹
                # s.t. Bσ = τ reads σ/W⁻¹ − Bᵀy = μ_lo − μ_hi, and a clipped muscle whose
                # multiplier has the wrong sign is not held by its bound; where they cannot,
                # a clipped muscle that could move towards meeting them is released
                g = sigma / Wi - np.einsum("kim,ki->km", B, y)
                by_sign = np.where(at_lo, g < -mu_tol, g > mu_tol)
                r = tau - np.einsum("kim,km->ki", B, sigma)
                met = np.abs(r).max(axis=1) <= self.feasibility_tol * std.frame_scale
                push = np.einsum("kim,ki->km", B, r)
                by_residual = np.where(at_lo, push > 0, push < 0)
                release = ~free & np.where(met[:, None], by_sign, by_residual)
            active = viol.any(axis=1) | release.any(axis=1)
            if not active.any():
                break
            its += active
            fixed = np.where(v_lo, lo, np.where(v_hi, hi, fixed))
            at_lo = np.where(viol, v_lo, at_lo)
            free = (free & ~viol) | release
        if self.bounds:
            sigma = np.clip(sigma, lo, hi)
        r = np.abs(problem.residual(sigma)).max(axis=1)
        ok = r <= self.feasibility_tol * std.frame_scale
        status = np.where(ok, "optimal", "failed").astype(object)
        bad = np.flatnonzero(~ok)
        if bad.size and self.bounds:
            so = StaticOptimization(Cost("stress", 2.0), feasibility_tol=self.feasibility_tol)
            infeasible, zl = so._least_violation(problem, std, bad)
            inf_idx = bad[infeasible]
            status[inf_idx] = "infeasible"
            # report the least-violation point (what the muscles can do at best) there
            sigma[inf_idx] = zl[infeasible] * std.s
            r[inf_idx] = np.abs(problem.subset(inf_idx).residual(sigma[inf_idx])).max(axis=1)
        status = status.astype(str)
        opt = status == "optimal"
        sig_out = np.where(opt[:, None], sigma, np.nan)
        tol_b = ACTIVE_TOL * std.s
        return Solution(
            sigma=sig_out, force=problem.pcsa * sig_out, lambda_hat=None, status=status,
            residual=r, at_lower=(sigma - lo) <= tol_b, at_upper=(hi - sigma) <= tol_b,
            objective=np.where(opt, self.cost.value(problem, sigma), np.nan),
            sigma_least_violation=np.where(opt[:, None], np.nan, sigma), reserve=None,
            reserve_share=None, iterations=its,
            solver="pseudoinverse (releasing)" if self.release else "pseudoinverse",
            wall_time=_time.perf_counter() - t0, muscle_names=tuple(problem.muscle_names),
            time=problem.time,
            info={"form": "per_frame", "cost": f"pseudoinverse ({self.cost.label()})",
                  "bounds": self.bounds, "release": self.release, "clipping_iterations": its,
                  "note": "'optimal' = post-processed pseudoinverse satisfies equations and "
                          "bounds; " + ("it is the p = 2 optimum (KKT conditions hold)"
                                        if self.release else
                                        "it is the QP optimum only where no bound is active")},
        )


def pseudoinverse(
    problem: JointProblem, cost: Cost | None = None, bounds: bool = True, release: bool = False
) -> Solution:
    """Functional shortcut for ``PseudoInverse(cost, bounds, release=release).solve(problem)``."""
    return PseudoInverse(cost, bounds, release=release).solve(problem)
