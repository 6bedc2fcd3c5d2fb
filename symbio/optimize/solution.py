"""Result of a static optimization over K frames."""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Solution", "STATUSES", "concatenated", "merged_solver"]

#: Per-frame statuses. Only "optimal" frames carry a solution in ``sigma``.
STATUSES = ("optimal", "infeasible", "failed")


@dataclass(frozen=True, eq=False)
class Solution:
    """Muscle stresses and diagnostics per frame.

    Frames whose status is not ``"optimal"`` have NaN in ``sigma``, ``force`` and
    ``lambda_hat``: they are never returned as if they were solutions. For an
    ``"infeasible"`` frame, ``sigma_least_violation`` holds the point within the bounds that
    minimises ‖residual‖∞ (what the muscles can do at best), ``residual`` is that minimum
    and ``at_lower`` / ``at_upper`` describe that point; for a ``"failed"`` frame they
    describe the solver's last point (also in ``sigma_least_violation``).

    Attributes
    ----------
    sigma, force : (K, m)
        Stresses [Pa] and forces F = A σ [N]; NaN where status != "optimal".
    lambda_hat : (K, L) or None
        Multipliers of the natural form; None for the joint form.
    status : (K,) str array
        "optimal" | "infeasible" | "failed".
    residual : (K,)
        ‖B σ (− Ĉᵀ λ̂) (+ R) − rhs‖∞ in the units of the rhs (N·m / N).
    at_lower, at_upper : (K, m) bool
        Muscles within ``active_tol`` · scale of σ_min / σ_max.
    objective : (K,)
        J(σ) of the muscles in physical units (NaN for non-optimal frames); the reserve
        penalty is not included.
    reserve : (K, rows) or None
        Reserve actuator generalized forces R (one per equation row; N·m or N).
    reserve_share : (K, rows) or None
        |R_i| / (|(B σ)_i| + |R_i|): the fraction of row i carried by its reserve (0 if both
        vanish).
    iterations : (K,) int
        Solver iterations per frame; -1 where the solver does not report them (batched
        calls, one trajectory solve: see ``info``).
    solver : str
        CasADi plugin(s) used, fallbacks included.
    wall_time : float
        Seconds spent in ``solve`` (building cached solvers included on the first call).
    info : dict
        Details: form, cost label, tolerances, fallback frames, trajectory iteration count,
        objective normalisation, reserve weight, and ``nlp_source``: "casadi" when the NLP
        was built from the problem's symbolic source (the emitted CasADi functions; then
        ``nlp_equations`` names them), "numeric" when from the numbers, None when no NLP
        was solved (LP/QP); ``bound_violation`` (K,): how far [Pa] the solver's σ lay
        outside its bounds (within the verified tolerance) before it was clipped onto
        them — 0 where the solver kept them, NaN on frames without a solution.
    """

    sigma: np.ndarray
    force: np.ndarray
    lambda_hat: np.ndarray | None
    status: np.ndarray
    residual: np.ndarray
    at_lower: np.ndarray
    at_upper: np.ndarray
    objective: np.ndarray
    sigma_least_violation: np.ndarray
    reserve: np.ndarray | None
    reserve_share: np.ndarray | None
    iterations: np.ndarray
    solver: str
    wall_time: float
    muscle_names: tuple[str, ...] = ()
    time: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        return self.sigma.shape[0]

    @classmethod
    def concatenate(cls, parts: Sequence[Solution]) -> Solution:
        """The frames of several solutions of one problem's consecutive frames (a long
        motion solved in chunks), one after the other: per-frame arrays concatenated, wall
        times and fallback counts summed, ``info`` of the first part otherwise (its
        per-frame ``bound_violation`` concatenated).

        >>> import numpy as np
        >>> one = Solution(np.ones((2, 1)), np.ones((2, 1)), None, np.array(["optimal"] * 2),
        ...                np.zeros(2), np.zeros((2, 1), bool), np.zeros((2, 1), bool),
        ...                np.zeros(2), np.full((2, 1), np.nan), None, None, np.full(2, -1),
        ...                "active-set", 0.5)
        >>> both = Solution.concatenate([one, one])
        >>> both.n_frames, both.solver, both.wall_time
        (4, 'active-set', 1.0)
        """
        parts = list(parts)
        if not parts:
            raise ValueError("no solutions to concatenate")
        if len(parts) == 1:
            return parts[0]
        first = parts[0]

        def cat(name: str):
            return concatenated(parts, name)

        solver, fallback = merged_solver(parts)
        info = dict(first.info)
        if "fallback_frames" in info:
            info["fallback_frames"] = fallback
        if "bound_violation" in info:
            info["bound_violation"] = np.concatenate(
                [s.info["bound_violation"] for s in parts]
            )
        info["chunks"] = len(parts)
        return cls(
            sigma=cat("sigma"), force=cat("force"), lambda_hat=cat("lambda_hat"),
            status=cat("status"), residual=cat("residual"), at_lower=cat("at_lower"),
            at_upper=cat("at_upper"), objective=cat("objective"),
            sigma_least_violation=cat("sigma_least_violation"), reserve=cat("reserve"),
            reserve_share=cat("reserve_share"), iterations=cat("iterations"), solver=solver,
            wall_time=float(sum(s.wall_time for s in parts)),
            muscle_names=first.muscle_names,
            time=None if first.time is None else cat("time"), info=info,
        )

    @property
    def optimal(self) -> np.ndarray:
        """(K,) bool: frames with a solution."""
        return self.status == "optimal"

    @property
    def ok(self) -> bool:
        """True when every frame is optimal."""
        return bool(np.all(self.optimal))

    @property
    def infeasible_frames(self) -> np.ndarray:
        return np.flatnonzero(self.status == "infeasible")

    @property
    def failed_frames(self) -> np.ndarray:
        return np.flatnonzero(self.status == "failed")

    def activation(self, sigma_max) -> np.ndarray:
        """σ / σ_max (the min–max and relative criteria's variable)."""
        return self.sigma / np.asarray(sigma_max, dtype=float)

    def summary(self) -> str:
        K = self.n_frames
        n_opt = int(np.sum(self.optimal))
        lines = [
            f"{self.info.get('cost', '?')} ({self.info.get('form', '?')}, {self.solver}): "
            f"{n_opt}/{K} optimal, {len(self.infeasible_frames)} infeasible, "
            f"{len(self.failed_frames)} failed, {self.wall_time * 1e3:.1f} ms",
        ]
        if n_opt:
            worst = np.max(self.residual[self.optimal])
            lines.append(f"  max residual (optimal frames): {worst:.3g}")
        if len(self.infeasible_frames):
            k = self.infeasible_frames
            lines.append(
                f"  infeasible frames {k.tolist()[:10]}{' …' if len(k) > 10 else ''}: "
                f"least residual up to {np.max(self.residual[k]):.3g}"
            )
        if self.reserve is not None and n_opt:
            lines.append(
                f"  reserve: max |R| {np.max(np.abs(self.reserve[self.optimal])):.3g}, "
                f"max share {np.max(self.reserve_share[self.optimal]):.3g}"
            )
        return "\n".join(lines)


#: the fallback counts at the end of a solver label (StaticOptimization.solve writes them)
_FALLBACKS = re.compile(r"(?: \+ \S+ fallback on \d+ frame\(s\))+$")


def merged_solver(parts: Sequence[Solution]) -> tuple[str, dict[str, int]]:
    """The solver label of several solutions' frames taken together, and their fallback
    counts summed: ``"active-set + daqp fallback on 3 frame(s)"`` when two chunks fell back
    on 1 and 2 frames."""
    fallback: dict[str, int] = {}
    for s in parts:
        for name, n in s.info.get("fallback_frames", {}).items():
            fallback[name] = fallback.get(name, 0) + n
    plugins = list(dict.fromkeys(_FALLBACKS.sub("", s.solver) for s in parts))
    label = "/".join(plugins) + "".join(
        f" + {n} fallback on {c} frame(s)" for n, c in fallback.items()
    )
    return label, fallback


def concatenated(parts: Sequence, name: str) -> np.ndarray | None:
    """The per-frame array ``name`` of several parts (solutions of consecutive frames)
    joined, or None when the parts carry none."""
    arrays = [getattr(x, name) for x in parts]
    return None if arrays[0] is None else np.concatenate(arrays)
