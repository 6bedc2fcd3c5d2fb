"""What the muscles can give: per frame and joint, the largest flexor and extensor torque
within the stress bounds, against the torque the motion demands.

In minimal coordinates each row i of eq. (20), ``Σ_j B_ij σ_j = τ_i``, is one generalized
force; in joint angles (relative coordinates) it is the torque about joint i, B_ij = A_j r_ij
with r_ij the signed moment arm (+ flexor). Over the box σ_min ≤ σ ≤ σ_max, row i alone
ranges over

    extensor_i = Σ_j min(B_ij σ_min,j, B_ij σ_max,j)
    flexor_i   = Σ_j max(B_ij σ_min,j, B_ij σ_max,j)

A frame whose demand τ_i lies outside [extensor_i, flexor_i] is infeasible because of joint
i alone — the direction and the amount say why. The rows are judged one at a time (a muscle
crossing two joints cannot be at its best for both at once), so a frame can also be
infeasible with every demand inside its range; :attr:`Capacity.coupled` says so only when
the frame is known to be infeasible.

>>> from symbio.optimize import JointProblem
>>> pr = JointProblem(B=[[[0.02, -0.01]]], tau=[[-6.0]], pcsa=[1.0, 1.0],
...                   sigma_min=[0.0, 0.0], sigma_max=[500.0, 500.0])
>>> cap = capacity(pr, ["E"])
>>> float(cap.flexor[0, 0]), float(cap.extensor[0, 0]), float(cap.shortfall[0, 0])
(10.0, -5.0, -1.0)
>>> cap.explain(0)
'E: needs 6 N·m extensor torque, the muscles give at most 5 N·m (short by 1 N·m)'
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from symbio.optimize.problem import JointProblem

__all__ = ["Capacity", "capacity"]


@dataclass(frozen=True)
class Capacity:
    """Demand and capacity per frame (K) and row (n), in the rows' units (N·m for joint
    angles). ``shortfall`` is signed: > 0 where the demand exceeds the flexor capacity,
    < 0 where it exceeds the extensor capacity (by that much), 0 inside the range."""

    names: tuple[str, ...]
    demand: np.ndarray  # (K, n) τ
    flexor: np.ndarray  # (K, n) largest Σ B σ
    extensor: np.ndarray  # (K, n) smallest Σ B σ
    unit: str = "N·m"

    @property
    def shortfall(self) -> np.ndarray:
        over = np.maximum(self.demand - self.flexor, 0.0)
        under = np.minimum(self.demand - self.extensor, 0.0)
        return over + under

    @property
    def exceeded(self) -> np.ndarray:
        """(K, n): the demand is outside what the muscles can give about that row."""
        return self.shortfall != 0.0

    def coupled(self, infeasible: np.ndarray) -> np.ndarray:
        """(K,): frames known to be infeasible (``infeasible``) although every row's demand
        is within its range — infeasible through the muscles that cross several joints."""
        return np.asarray(infeasible, bool) & ~self.exceeded.any(axis=1)

    def explain(self, k: int) -> str:
        """Why frame ``k`` cannot be served, one clause per row whose demand is out of range
        (empty if none is)."""
        parts = []
        for i, name in enumerate(self.names):
            short = float(self.shortfall[k, i])
            if short == 0.0:
                continue
            word, give = (
                ("flexor", self.flexor[k, i]) if short > 0 else ("extensor", -self.extensor[k, i])
            )
            parts.append(
                f"{name}: needs {abs(self.demand[k, i]):.3g} {self.unit} {word} torque, the "
                f"muscles give at most {max(float(give), 0.0):.3g} {self.unit} (short by "
                f"{abs(short):.3g} {self.unit})"
            )
        return "; ".join(parts)


def capacity(problem: JointProblem, names: Sequence[str] | None = None) -> Capacity:
    """The :class:`Capacity` of a problem in minimal coordinates (eq. 20): per frame and
    row the range of Σ_j B_ij σ_j over the stress bounds, and the demand τ. ``names``
    label the rows (default ``q0``, ``q1``…)."""
    if not isinstance(problem, JointProblem):
        raise TypeError("capacity is defined for the equations of minimal coordinates (eq. 20)")
    B = problem.B
    lo = B * problem.sigma_min[:, None, :]
    hi = B * problem.sigma_max[:, None, :]
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        # an unbounded stress acting on a row: that direction has no limit
        lo = np.where(np.isnan(lo), 0.0, lo)
        hi = np.where(np.isnan(hi), 0.0, hi)
    n = B.shape[1]
    labels = tuple(names) if names is not None else tuple(f"q{i}" for i in range(n))
    if len(labels) != n:
        raise ValueError(f"names must have {n} entries, got {len(labels)}")
    return Capacity(
        labels, problem.tau.copy(), np.maximum(lo, hi).sum(axis=2), np.minimum(lo, hi).sum(axis=2)
    )
