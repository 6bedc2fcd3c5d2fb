"""Per-frame numeric data of a static-optimization problem (seed 004, eqs. 20–21).

These classes only hold and validate arrays; they know nothing of how the matrices were
computed (kernels, SymPy, hand-written) nor of the solvers.

Shapes (K frames, m muscles, n joint coordinates, N natural coordinates, L constraints):

* :class:`JointProblem`, eq. (20):  ``B`` (K, n, m), ``tau`` (K, n); the equations of
  motion read ``B[k] @ sigma[k] = tau[k]`` with ``tau = M̄ q̈ + d̄ − f̄_g`` (given).
* :class:`NaturalProblem`, eq. (21): ``B_hat`` (K, N, m), ``C_hat`` (K, L, N), ``b`` (K, N);
  the equations read ``B_hat[k] @ sigma[k] − C_hat[k].T @ lambda_hat[k] = b[k]`` with
  ``b = M̂ ẍ − f̂_g`` and ``lambda_hat`` free (the paper's eq. 19 rearranged).

Muscle data: ``pcsa`` A (m,) [m²], ``sigma_min`` / ``sigma_max`` [Pa] (scalars, (m,) or
(K, m)), optional shortening velocity ``velocity`` v (K, m) [m/s] for the power cost.
F = A σ, F_max = A σ_max.

A single frame may be given without the leading K axis (``B`` of shape (n, m) etc.).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["JointProblem", "NaturalProblem", "problem_from_equations"]


def _frames(a, name: str, ndim: int) -> np.ndarray:
    """``a`` as float64 with a leading frame axis (added if ``a`` has ``ndim − 1`` axes)."""
    arr = np.array(a, dtype=float)
    if arr.ndim == ndim - 1:
        arr = arr[None]
    if arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} axes (frames first), got shape {arr.shape}")
    return arr


def _per_muscle(a, name: str, K: int, m: int) -> np.ndarray:
    """Broadcast a scalar, (m,) or (K, m) array to (K, m) float64."""
    arr = np.array(a, dtype=float)
    if arr.ndim == 0 or arr.shape == (m,) or arr.shape == (K, m) or arr.shape == (1, m):
        return np.broadcast_to(arr, (K, m)).copy()
    raise ValueError(f"{name} must be a scalar, ({m},) or ({K}, {m}); got shape {arr.shape}")


@dataclass(eq=False)
class _Muscles:
    pcsa: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    velocity: np.ndarray | None
    muscle_names: tuple[str, ...]
    time: np.ndarray | None


def _check_muscles(K, m, pcsa, sigma_min, sigma_max, velocity, muscle_names, time) -> _Muscles:
    pcsa_a = np.array(pcsa, dtype=float).reshape(-1)
    if pcsa_a.shape != (m,):
        raise ValueError(f"pcsa must have shape ({m},), got {np.shape(pcsa)}")
    if not np.all(np.isfinite(pcsa_a)) or np.any(pcsa_a <= 0):
        raise ValueError("pcsa must be finite and positive")
    lo = _per_muscle(sigma_min, "sigma_min", K, m)
    hi = _per_muscle(sigma_max, "sigma_max", K, m)
    if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
        raise ValueError("sigma_min / sigma_max contain NaN")
    if np.any(lo > hi):
        j = int(np.argwhere(lo > hi)[0][1])
        raise ValueError(f"sigma_min > sigma_max for muscle {j}")
    if np.any(lo == np.inf) or np.any(hi == -np.inf):
        raise ValueError("sigma_min must be < +inf and sigma_max > -inf")
    v = None
    if velocity is not None:
        v = _frames(velocity, "velocity", 2)
        if v.shape != (K, m):
            raise ValueError(f"velocity must have shape ({K}, {m}), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("velocity must be finite")
    if muscle_names is None:
        names = tuple(f"m{j + 1}" for j in range(m))
    else:
        names = tuple(str(s) for s in muscle_names)
        if len(names) != m:
            raise ValueError(f"muscle_names has {len(names)} entries, expected {m}")
    t = None
    if time is not None:
        t = np.array(time, dtype=float).reshape(-1)
        if t.shape != (K,):
            raise ValueError(f"time must have shape ({K},), got {np.shape(time)}")
    return _Muscles(pcsa_a, lo, hi, v, names, t)


class _ProblemBase:
    """Shared muscle data and helpers. Subclasses set ``A_eq`` style accessors."""

    pcsa: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    velocity: np.ndarray | None
    muscle_names: tuple[str, ...]
    time: np.ndarray | None

    def _set_muscles(self, mus: _Muscles) -> None:
        object.__setattr__(self, "pcsa", mus.pcsa)
        object.__setattr__(self, "sigma_min", mus.sigma_min)
        object.__setattr__(self, "sigma_max", mus.sigma_max)
        object.__setattr__(self, "velocity", mus.velocity)
        object.__setattr__(self, "muscle_names", mus.muscle_names)
        object.__setattr__(self, "time", mus.time)

    @property
    def n_frames(self) -> int:
        return self.muscle_matrix.shape[0]

    @property
    def n_muscles(self) -> int:
        return self.muscle_matrix.shape[2]

    @property
    def n_rows(self) -> int:
        """Number of equations per frame (n for the joint form, N for the natural form)."""
        return self.muscle_matrix.shape[1]

    @property
    def n_multipliers(self) -> int:
        return 0

    @property
    def force_max(self) -> np.ndarray:
        """F_max = A σ_max, (K, m)."""
        return self.pcsa * self.sigma_max

    # Implemented by subclasses -------------------------------------------------------
    @property
    def muscle_matrix(self) -> np.ndarray:  # (K, rows, m)
        raise NotImplementedError

    @property
    def rhs(self) -> np.ndarray:  # (K, rows)
        raise NotImplementedError

    def multiplier_matrix(self) -> np.ndarray | None:
        """Coefficient of λ̂ in the equations, (K, rows, L), or None (joint form)."""
        return None

    def residual(
        self,
        sigma: np.ndarray,
        lambda_hat: np.ndarray | None = None,
        reserve: np.ndarray | None = None,
    ) -> np.ndarray:
        """Residual of the equations of motion per frame and row, (K, rows), in the units of
        the right-hand side: ``B σ (− Ĉᵀ λ̂) (+ R) − rhs``."""
        sigma = np.asarray(sigma, dtype=float)
        r = np.einsum("kim,km->ki", self.muscle_matrix, sigma) - self.rhs
        Cm = self.multiplier_matrix()
        if Cm is not None:
            if lambda_hat is None:
                raise ValueError("the natural form needs lambda_hat for its residual")
            r = r + np.einsum("kil,kl->ki", Cm, np.asarray(lambda_hat, dtype=float))
        if reserve is not None:
            r = r + np.asarray(reserve, dtype=float)
        return r

    def subset(self, frames) -> _ProblemBase:
        """The same problem restricted to the given frames (index array or mask)."""
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class JointProblem(_ProblemBase):
    """Eq. (20): for every frame k, ``B[k] σ = tau[k]`` with σ_min ≤ σ ≤ σ_max.

    >>> import numpy as np
    >>> pb = JointProblem(B=np.ones((3, 1, 2)), tau=np.ones((3, 1)), pcsa=[1e-4, 2e-4],
    ...                   sigma_min=0.0, sigma_max=1e6)
    >>> pb.n_frames, pb.n_rows, pb.n_muscles
    (3, 1, 2)
    """

    B: np.ndarray
    tau: np.ndarray
    pcsa: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    velocity: np.ndarray | None = None
    muscle_names: Sequence[str] | None = None
    time: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        B = _frames(self.B, "B", 3)
        K, n, m = B.shape
        tau = _frames(self.tau, "tau", 2)
        if tau.shape != (K, n):
            raise ValueError(f"tau must have shape ({K}, {n}), got {tau.shape}")
        if not (np.all(np.isfinite(B)) and np.all(np.isfinite(tau))):
            raise ValueError("B and tau must be finite")
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "tau", tau)
        self._set_muscles(
            _check_muscles(K, m, self.pcsa, self.sigma_min, self.sigma_max, self.velocity,
                           self.muscle_names, self.time)
        )

    @property
    def muscle_matrix(self) -> np.ndarray:
        return self.B

    @property
    def rhs(self) -> np.ndarray:
        return self.tau

    def subset(self, frames) -> JointProblem:
        idx = np.arange(self.n_frames)[frames]
        return JointProblem(
            self.B[idx], self.tau[idx], self.pcsa, self.sigma_min[idx], self.sigma_max[idx],
            None if self.velocity is None else self.velocity[idx], self.muscle_names,
            None if self.time is None else self.time[idx],
        )


@dataclass(frozen=True, eq=False)
class NaturalProblem(_ProblemBase):
    """Eq. (21): unknowns [σ; λ̂], ``B_hat[k] σ − C_hat[k]ᵀ λ̂ = b[k]``, σ bounded, λ̂ free.

    ``b = M̂ ẍ − f̂_g`` (the paper writes M̂ẍ = f̂_g + B̂σ − Ĉᵀλ̂).
    """

    B_hat: np.ndarray
    C_hat: np.ndarray
    b: np.ndarray
    pcsa: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    velocity: np.ndarray | None = None
    muscle_names: Sequence[str] | None = None
    time: np.ndarray | None = field(default=None)

    def __post_init__(self) -> None:
        Bh = _frames(self.B_hat, "B_hat", 3)
        K, N, m = Bh.shape
        Ch = _frames(self.C_hat, "C_hat", 3)
        if Ch.shape[0] != K or Ch.shape[2] != N:
            raise ValueError(f"C_hat must have shape ({K}, L, {N}), got {Ch.shape}")
        b = _frames(self.b, "b", 2)
        if b.shape != (K, N):
            raise ValueError(f"b must have shape ({K}, {N}), got {b.shape}")
        if not (np.all(np.isfinite(Bh)) and np.all(np.isfinite(Ch)) and np.all(np.isfinite(b))):
            raise ValueError("B_hat, C_hat and b must be finite")
        object.__setattr__(self, "B_hat", Bh)
        object.__setattr__(self, "C_hat", Ch)
        object.__setattr__(self, "b", b)
        self._set_muscles(
            _check_muscles(K, m, self.pcsa, self.sigma_min, self.sigma_max, self.velocity,
                           self.muscle_names, self.time)
        )

    @property
    def muscle_matrix(self) -> np.ndarray:
        return self.B_hat

    @property
    def rhs(self) -> np.ndarray:
        return self.b

    @property
    def n_multipliers(self) -> int:
        return self.C_hat.shape[1]

    def multiplier_matrix(self) -> np.ndarray:
        return -np.swapaxes(self.C_hat, 1, 2)

    def subset(self, frames) -> NaturalProblem:
        idx = np.arange(self.n_frames)[frames]
        return NaturalProblem(
            self.B_hat[idx], self.C_hat[idx], self.b[idx], self.pcsa, self.sigma_min[idx],
            self.sigma_max[idx], None if self.velocity is None else self.velocity[idx],
            self.muscle_names, None if self.time is None else self.time[idx],
        )


def problem_from_equations(
    equations,
    model=None,
    *,
    pcsa=None,
    sigma_min=None,
    sigma_max=None,
    velocity=None,
    muscle_names=None,
    time=None,
) -> JointProblem | NaturalProblem:
    """The problem of per-frame equations ``equations`` (``B``, ``rhs`` and, with
    multipliers, ``C``: :class:`symbio.formulations.FrameEquations`): eq. (20) without
    multipliers, eq. (21) with. Muscle data come from ``model`` unless given (e.g. per
    frame, from a parameter sample)."""
    if model is not None:
        pcsa = np.array([m.pcsa for m in model.muscles]) if pcsa is None else pcsa
        if sigma_min is None:
            sigma_min = np.array([m.stress_min for m in model.muscles])
        if sigma_max is None:
            sigma_max = np.array([m.stress_max for m in model.muscles])
        if muscle_names is None:
            muscle_names = tuple(m.name for m in model.muscles)
    if equations.C is None:
        return JointProblem(
            equations.B, equations.rhs, pcsa, sigma_min, sigma_max, velocity=velocity,
            muscle_names=muscle_names, time=time,
        )
    return NaturalProblem(
        equations.B, equations.C, equations.rhs, pcsa, sigma_min, sigma_max, velocity=velocity,
        muscle_names=muscle_names, time=time,
    )
