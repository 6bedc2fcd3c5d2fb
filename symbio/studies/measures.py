"""Quantities the studies measure on solutions, the same for every study."""

from __future__ import annotations

import numpy as np

from symbio.model import Model
from symbio.solve import MotionSolution
from symbio.studies.criteria import threshold

__all__ = ["SYNTHETIC_NOTE", "active_mask", "f_max", "infeasible", "reaction_magnitude"]

SYNTHETIC_NOTE = (
    "SYNTHETIC motion: a flexion-extension task standing in for the recorded motion of "
    "seed 004, which is not available"
)


def f_max(model: Model) -> np.ndarray:
    """Maximal isometric force σ_max·A of each muscle [N]."""
    return np.array([m.pcsa * m.stress_max for m in model.muscles])


def active_mask(model: Model, sol: MotionSolution, margin: float | None = None) -> np.ndarray:
    """(K, m) True where a muscle's stress is above σ_min by more than ``margin``·(σ_max −
    σ_min) (default: the ``active`` threshold)."""
    margin = threshold("active") if margin is None else margin
    smin = np.array([m.stress_min for m in model.muscles])
    smax = np.array([m.stress_max for m in model.muscles])
    return np.nan_to_num(sol.sigma, nan=-np.inf) > smin + margin * (smax - smin)


def reaction_magnitude(sol: MotionSolution, joint: str) -> np.ndarray:
    """|R| of a joint per frame [N] (NaN on frames without a solution)."""
    r = sol.reactions[joint]
    return np.hypot(r[:, 0], r[:, 1])


def infeasible(sol: MotionSolution) -> int:
    """Number of frames whose status is not 'optimal'."""
    return int(np.sum(sol.status != "optimal"))


def busiest_joint(model: Model) -> str:
    """The joint crossed by the most muscles (ties: the later joint in model order)."""
    counts = {j.name: 0 for j in model.joints}
    for m in model.muscles:
        for j in model.crossed_joints(m):
            counts[j] += 1
    return max(reversed(list(counts)), key=lambda j: counts[j])
