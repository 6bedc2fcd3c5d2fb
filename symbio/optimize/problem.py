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

Optionally a problem carries its *symbolic source* (:class:`SymbolicSource`): the same
equations as functions of each frame's kernel arguments θ = (q, q̇, q̈, s, params), as
CasADi expressions (from a kernel package's emitted CasADi functions), with the per-frame
argument arrays. The NLP solvers build their problems from it (see
:mod:`symbio.optimize.backends.nlp`); the arrays above stay the reference every solution
is checked against. Problems built directly from arrays have no source.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from symbio.geometry.posture import path_lengths

__all__ = [
    "JointProblem",
    "NaturalProblem",
    "SymbolicEquations",
    "SymbolicSource",
    "problem_from_equations",
]

#: the kernel arguments of one frame, in the order of θ
EQUATION_ARGUMENTS = ("q", "qd", "qdd", "s", "params")
#: the arguments of the shortening velocities (a subset of θ)
VELOCITY_ARGUMENTS = ("q", "qd", "s", "params")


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


@dataclass(frozen=True)
class SymbolicEquations:
    """The equations of one frame as functions of its kernel arguments, for NLPs.

    ``equations(q, qd, qdd, s, params)`` returns ``(B, rhs, C)`` — C None for eq. (20)
    ``B σ = rhs``, else the constraint Jacobian of eq. (21) ``B σ − Cᵀ λ = rhs`` — and
    ``velocities(q, qd, s, params)`` the shortening velocities v (m,) (power cost; may be
    None), both for CasADi arguments (column vectors; SX, MX or DM) and giving CasADi
    expressions: :meth:`symbio.formulations.Formulation.symbolic_equations` and
    ``symbolic_velocities``. ``sizes`` are the lengths of q, qd, qdd, s, params.

    Two instances are equal when their ``key`` and sizes are (the callables are not
    compared): the solvers built from them are cached by it, so ``key`` must identify the
    functions (e.g. the coordinate set and the kernel package's module name)."""

    equations: Callable = field(compare=False, repr=False)
    velocities: Callable | None = field(compare=False, repr=False)
    sizes: tuple[int, ...]
    constrained: bool
    key: Hashable
    label: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        sizes = tuple(int(n) for n in self.sizes)
        if len(sizes) != len(EQUATION_ARGUMENTS) or min(sizes) < 0:
            raise ValueError(f"sizes must give the lengths of {', '.join(EQUATION_ARGUMENTS)}")
        object.__setattr__(self, "sizes", sizes)

    @property
    def n_theta(self) -> int:
        return sum(self.sizes)

    def split(self, theta) -> dict:
        """The named arguments (q, qd, qdd, s, params) of one frame's θ (a column)."""
        out, at = {}, 0
        for name, n in zip(EQUATION_ARGUMENTS, self.sizes, strict=True):
            out[name] = theta[at:at + n]
            at += n
        return out

    def terms(self, theta):
        """(B, rhs, M) of one frame, M the coefficient of the multipliers in the equations
        (−Cᵀ, as :meth:`NaturalProblem.multiplier_matrix`) or None."""
        a = self.split(theta)
        B, rhs, C = self.equations(*(a[n] for n in EQUATION_ARGUMENTS))
        if (C is None) == self.constrained:
            raise ValueError(f"{self.label or self.key}: the equations "
                             f"{'lack' if self.constrained else 'have'} a constraint Jacobian")
        return B, rhs, (None if C is None else -C.T)

    def shortening_velocities(self, theta):
        """v (m,) of one frame, or None without ``velocities``."""
        if self.velocities is None:
            return None
        a = self.split(theta)
        return self.velocities(*(a[n] for n in VELOCITY_ARGUMENTS))


@dataclass(frozen=True, eq=False)
class SymbolicSource:
    """A problem's symbolic source: its :class:`SymbolicEquations` and each frame's
    arguments ``arguments`` (name → (K, size) for q, qd, qdd, s, params; a (size,) row is
    shared by all frames)."""

    equations: SymbolicEquations
    arguments: Mapping[str, np.ndarray]

    def __post_init__(self) -> None:
        K = None
        for name in EQUATION_ARGUMENTS:
            if name not in self.arguments:
                raise ValueError(f"the symbolic source lacks the argument {name!r}")
            a = np.asarray(self.arguments[name], dtype=float)
            if a.ndim == 2:
                K = a.shape[0] if K is None else K
                if a.shape[0] != K:
                    raise ValueError("the arguments of the symbolic source differ in frames")
        K = 1 if K is None else K
        args = {}
        for name, n in zip(EQUATION_ARGUMENTS, self.equations.sizes, strict=True):
            a = np.asarray(self.arguments[name], dtype=float)
            a = a[None] if a.ndim == 1 else a
            if a.ndim != 2 or a.shape[1] != n:
                raise ValueError(f"argument {name} of the symbolic source must have {n} "
                                 f"columns, got shape {a.shape}")
            a = np.broadcast_to(a, (K, n)).copy()
            if not np.all(np.isfinite(a)):
                raise ValueError(f"argument {name} of the symbolic source is not finite")
            args[name] = a
        object.__setattr__(self, "arguments", args)

    @property
    def n_frames(self) -> int:
        return self.arguments["q"].shape[0]

    def theta(self) -> np.ndarray:
        """(K, n_θ): every frame's θ = [q; qd; qdd; s; params]."""
        return np.concatenate([self.arguments[n] for n in EQUATION_ARGUMENTS], axis=1)

    def subset(self, idx) -> SymbolicSource:
        return SymbolicSource(self.equations, {n: a[idx] for n, a in self.arguments.items()})


def _check_source(source, K: int, constrained: bool) -> None:
    if source is None:
        return
    if not isinstance(source, SymbolicSource):
        raise TypeError("source must be a SymbolicSource or None")
    if source.n_frames != K:
        raise ValueError(f"the symbolic source has {source.n_frames} frames, the problem {K}")
    if source.equations.constrained != constrained:
        kind = "eq. (21) (with multipliers)" if constrained else "eq. (20)"
        raise ValueError(f"the symbolic source does not give the equations of {kind}")


@dataclass(eq=False)
class _Muscles:
    pcsa: np.ndarray
    sigma_min: np.ndarray
    sigma_max: np.ndarray
    velocity: np.ndarray | None
    muscle_names: tuple[str, ...]
    time: np.ndarray | None


def _check_reference_length(length, m: int) -> np.ndarray | None:
    if length is None:
        return None
    arr = np.array(length, dtype=float)
    if arr.shape != (m,):
        raise ValueError(f"reference_length must have shape ({m},), got {arr.shape}")
    if not (np.all(np.isfinite(arr)) and np.all(arr > 0)):
        raise ValueError("reference_length must be finite and positive")
    return arr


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
    reference_length: np.ndarray | None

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
    source: SymbolicSource | None = field(default=None, repr=False)
    reference_length: np.ndarray | None = field(default=None, repr=False)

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
        _check_source(self.source, K, constrained=False)
        self._set_muscles(
            _check_muscles(K, m, self.pcsa, self.sigma_min, self.sigma_max, self.velocity,
                           self.muscle_names, self.time)
        )
        object.__setattr__(
            self, "reference_length", _check_reference_length(self.reference_length, m)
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
            None if self.source is None else self.source.subset(idx),
            self.reference_length,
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
    source: SymbolicSource | None = field(default=None, repr=False)
    reference_length: np.ndarray | None = field(default=None, repr=False)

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
        _check_source(self.source, K, constrained=True)
        self._set_muscles(
            _check_muscles(K, m, self.pcsa, self.sigma_min, self.sigma_max, self.velocity,
                           self.muscle_names, self.time)
        )
        object.__setattr__(
            self, "reference_length", _check_reference_length(self.reference_length, m)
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
            None if self.source is None else self.source.subset(idx),
            self.reference_length,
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
    source: SymbolicSource | None = None,
    reference_length=None,
) -> JointProblem | NaturalProblem:
    """The problem of per-frame equations ``equations`` (``B``, ``rhs`` and, with
    multipliers, ``C``: :class:`symbio.formulations.FrameEquations`): eq. (20) without
    multipliers, eq. (21) with. Muscle data come from ``model`` unless given (e.g. per
    frame, from a parameter sample); ``source`` is the equations' symbolic source, if any;
    ``reference_length`` (m,) the muscles' path lengths at the model's reference posture
    (the volume cost's V = A l; from ``model`` where every length is positive)."""
    if model is not None:
        pcsa = np.array([m.pcsa for m in model.muscles]) if pcsa is None else pcsa
        if sigma_min is None:
            sigma_min = np.array([m.stress_min for m in model.muscles])
        if sigma_max is None:
            sigma_max = np.array([m.stress_max for m in model.muscles])
        if muscle_names is None:
            muscle_names = tuple(m.name for m in model.muscles)
        if reference_length is None:
            reference_length = reference_lengths(model)
    if equations.C is None:
        return JointProblem(
            equations.B, equations.rhs, pcsa, sigma_min, sigma_max, velocity=velocity,
            muscle_names=muscle_names, time=time, source=source,
            reference_length=reference_length,
        )
    return NaturalProblem(
        equations.B, equations.C, equations.rhs, pcsa, sigma_min, sigma_max, velocity=velocity,
        muscle_names=muscle_names, time=time, source=source,
            reference_length=reference_length,
    )


def reference_lengths(model) -> np.ndarray | None:
    """Path lengths at the model's reference posture, or None if one is not positive (an
    effective path's length offset is a default, not a measured length)."""
    lengths = path_lengths(model, dict(model.reference_posture))
    return lengths if np.all(np.isfinite(lengths)) and np.all(lengths > 0) else None

