"""Static optimization with muscle physiology (issue 15; seed 001, eqs. 12–17).

With a rigid tendon a muscle's force at frame k is affine in its activation,
F_k = g_k a_k + p_k (gain g = F₀ f_L f_V cos α, offset p = F₀ f_PE cos α:
:meth:`symbio.model.hill.HillUnit.force_terms`; an ideal force generator is the case
g = A σ_max, p = 0, a = σ/σ_max). The equations of motion of either form, B σ (− Cᵀλ) = rhs
with F = A σ, then read in the activations

    B diag(g/A) a (− Cᵀλ) = rhs − B (p/A),          a_min ≤ a ≤ a_max

— a problem of the same class, solved by the same solvers and checked by the same KKT
test, whose variables are activations (the costs Σ aᵖ, ...). :class:`ActivationMap` holds
(g, p) and maps the problem and its solution back to forces.

Phys. 2 bounds a ∈ [a_min, 1] on every frame (seed 001 eqs. 12–14); Phys. 3 takes the
bounds of frame k from the activation a_{k−1} of the frame before through the analytic
activation dynamics (:func:`activation_bounds`, eq. 15), so its frames are solved in order.

>>> import numpy as np
>>> from symbio.optimize import JointProblem
>>> pb = JointProblem(B=[[[0.02e-4, -0.01e-4]]], tau=[[3.0]], pcsa=[1e-4, 1e-4],
...                   sigma_min=0.0, sigma_max=1e6)
>>> amap = ActivationMap(gain=[[200.0, 100.0]], offset=[[0.0, 10.0]])
>>> act = amap.problem(pb, a_min=0.0, a_max=1.0)
>>> act.B[0].tolist(), act.tau[0].tolist()   # 0.02 m x 200 N, -0.01 m x 100 N; 3 + 0.1
([[4.0, -1.0]], [3.1])
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from symbio import progress as _progress
from symbio.optimize.problem import JointProblem, NaturalProblem
from symbio.optimize.solution import Solution

__all__ = [
    "MUSCLE_MODELS",
    "ActivationMap",
    "Activations",
    "MuscleModel",
    "Phys2",
    "Phys3",
    "activation_bounds",
]


@dataclass(frozen=True, eq=False)
class ActivationMap:
    """F = ``gain`` · a + ``offset`` per frame and muscle, both (K, m) [N]."""

    gain: np.ndarray
    offset: np.ndarray

    def __post_init__(self) -> None:
        g = np.atleast_2d(np.asarray(self.gain, dtype=float))
        p = np.atleast_2d(np.asarray(self.offset, dtype=float))
        if g.shape != p.shape:
            raise ValueError(f"gain {g.shape} and offset {p.shape} differ in shape")
        if not (np.all(np.isfinite(g)) and np.all(np.isfinite(p))):
            raise ValueError("gain and offset must be finite")
        if np.any(g < 0):
            raise ValueError("a muscle's force cannot fall as its activation grows (gain < 0)")
        object.__setattr__(self, "gain", g)
        object.__setattr__(self, "offset", p)

    def problem(
        self, problem: JointProblem | NaturalProblem, a_min, a_max, f0=None
    ) -> JointProblem | NaturalProblem:
        """``problem`` (in stresses, F = A σ) rewritten in the activations, bounded by
        ``a_min`` and ``a_max`` (scalars, (m,) or (K, m)). Its ``pcsa`` becomes ``f0``
        (default: the gains' largest value per muscle), the force per unit of activation
        that the force-weighted costs weigh a by (F₀ in a solve: :class:`Activations`).
        The symbolic source is dropped (it gives the equations in stresses); the NLPs then
        take the numbers."""
        K, m = self.gain.shape
        if problem.n_frames != K or problem.n_muscles != m:
            raise ValueError(f"the map has {K} frames of {m} muscles, the problem "
                             f"{problem.n_frames} of {problem.n_muscles}")
        per_area = self.gain / problem.pcsa
        passive = np.einsum("kim,km->ki", problem.muscle_matrix, self.offset / problem.pcsa)
        B = problem.muscle_matrix * per_area[:, None, :]
        if f0 is None:
            f0 = np.maximum(self.gain.max(axis=0), 1e-12)
        common = {"pcsa": np.asarray(f0, dtype=float), "sigma_min": a_min,
                  "sigma_max": a_max, "source": None}
        if isinstance(problem, JointProblem):
            return replace(problem, B=B, tau=problem.tau - passive, **common)
        return replace(problem, B_hat=B, b=problem.b - passive, **common)

    def forces(self, activation: np.ndarray) -> np.ndarray:
        """F = g a + p [N], (K, m)."""
        return self.gain * np.asarray(activation, dtype=float) + self.offset

    def subset(self, frames) -> ActivationMap:
        return ActivationMap(self.gain[frames], self.offset[frames])


def activation_bounds(previous, dt: float, tau_act, tau_deact, a_min=0.0):
    """The activations reachable at t_k from a(t_{k−1}) = ``previous`` in ``dt`` [s]
    (seed 001 eq. 15, its analytic solution with the excitation held at 0 or 1): the
    lower bound a_{k−1} e^{−dt/τ_deact} (u = 0, no lower than ``a_min``) and the upper
    1 + (a_{k−1} − 1) e^{−dt/τ_act} (u = 1).

    >>> lo, hi = activation_bounds(0.5, 0.01, 0.01, 0.04)
    >>> round(float(lo), 6), round(float(hi), 6)
    (0.3894, 0.81606)
    """
    a = np.asarray(previous, dtype=float)
    lower = a * np.exp(-dt / np.asarray(tau_deact, dtype=float))
    upper = 1.0 + (a - 1.0) * np.exp(-dt / np.asarray(tau_act, dtype=float))
    return np.maximum(lower, a_min), upper


@dataclass(frozen=True, eq=False)
class Activations:
    """The activation limits and time constants of a model's muscles, (m,) each:
    ``f0`` the force per unit activation that force-weighted costs weigh a by (F₀; A σ_max
    for an ideal force generator), ``a_min`` (a Hill unit's minimum activation; σ_min/σ_max
    for an ideal force generator), ``tau_act`` and ``tau_deact`` [s] (0 for an ideal force
    generator: no dynamics)."""

    f0: np.ndarray
    a_min: np.ndarray
    tau_act: np.ndarray
    tau_deact: np.ndarray


class MuscleModel(ABC):
    """How a muscle's force follows from its activation in static optimization: one class
    per model, registered by ``name`` (the ``--muscle-model`` of a solve)."""

    name: ClassVar[str]
    #: the frames depend on one another (solved in order, never in chunks)
    sequential: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if isinstance(cls.__dict__.get("name"), str):
            MUSCLE_MODELS[cls.name] = cls

    def refuses(self, cost, reserve) -> str | None:
        """Why this model cannot take ``cost`` or ``reserve``, or None (it can)."""
        return None

    @abstractmethod
    def solve(self, optimizer, problem, amap: ActivationMap, limits: Activations,
              time: np.ndarray) -> Solution:
        """Solve ``problem`` (in stresses) for the activations with ``optimizer`` (a
        :class:`~symbio.optimize.StaticOptimization`); the Solution's ``sigma`` are the
        activations, its ``force`` F₀-weighted activations (use :meth:`ActivationMap.forces`)."""


#: muscle model name → class
MUSCLE_MODELS: dict[str, type[MuscleModel]] = {}


class Phys2(MuscleModel):
    """Rigid tendon, activation dynamics ignored (seed 001 eqs. 12–14): a_min ≤ a ≤ 1 on
    every frame."""

    name = "phys2"

    def solve(self, optimizer, problem, amap, limits, time):
        return optimizer.solve(amap.problem(problem, limits.a_min, 1.0, f0=limits.f0))


class Phys3(MuscleModel):
    """Rigid tendon with activation dynamics (seed 001 eqs. 15–17): the bounds of frame k
    are those reachable from the activations solved at frame k − 1 (:func:`activation_bounds`),
    [a_min, 1] at the first frame and after a frame without a solution."""

    name = "phys3"
    sequential = True

    def refuses(self, cost, reserve) -> str | None:
        """Why Phys. 3 cannot take ``cost`` (a :class:`~symbio.optimize.Cost`) or reserves,
        or None. Its frames are solved one at a time with their own bounds, so nothing may
        take a scale from the whole motion (the power cost's regularization, the reserves'
        weight against the mean cost) or from the bounds (the relative and min-max costs
        weigh a by 1/a_max, which Phys. 3 changes from frame to frame)."""
        if reserve is not None:
            return "reserve actuators (their weight is set against the whole motion's cost)"
        if getattr(cost, "regularization", 0):
            return "the regularized power cost (its scale is the whole motion's top speed)"
        if getattr(cost, "kind", "") in ("relative", "minmax"):
            return (f"the {cost.kind} cost (it weighs a by 1/a_max, and Phys. 3's a_max "
                    "changes from frame to frame)")
        return None

    def solve(self, optimizer, problem, amap, limits, time):
        K, m = amap.gain.shape
        why = self.refuses(optimizer.cost, optimizer.reserve)
        if why is not None:
            raise ValueError(f"Phys. 3 cannot take {why}")
        lower = np.broadcast_to(limits.a_min, (K, m)).copy()
        upper = np.ones((K, m))
        parts = []
        previous = None
        show = _progress.shown(optimizer.progress)
        frame = replace(optimizer, progress=False)
        bar = _progress.bar(K, "static optimization (phys3)", unit="frame") if show else None
        try:
            for k in range(K):
                if previous is not None:
                    dt = float(time[k] - time[k - 1])
                    lower[k], upper[k] = _reachable(previous, dt, limits)
                part = frame.solve(amap.subset([k]).problem(
                    problem.subset([k]), lower[k], upper[k], f0=limits.f0))
                parts.append(part)
                ok = part.status[0] == "optimal"
                previous = part.sigma[0] if ok else None
                if bar is not None:
                    bar.update(1)
        finally:
            if bar is not None:
                bar.close()
        return Solution.concatenate(parts)


def _reachable(previous: np.ndarray, dt: float, limits: Activations):
    """:func:`activation_bounds` where a muscle has dynamics; [a_min, 1] where it has none
    (an ideal force generator, τ = 0)."""
    dynamic = (limits.tau_act > 0) & (limits.tau_deact > 0)
    tau_a = np.where(dynamic, limits.tau_act, 1.0)
    tau_d = np.where(dynamic, limits.tau_deact, 1.0)
    lo, hi = activation_bounds(previous, dt, tau_a, tau_d, limits.a_min)
    return np.where(dynamic, lo, limits.a_min), np.where(dynamic, hi, 1.0)
