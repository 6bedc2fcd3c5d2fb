"""Scaled per-frame standard form shared by every backend.

Physical data are badly scaled for solvers (σ ~ 1e6 Pa, B̄ entries ~ 1e-6 m³, J ~ 1e12 Pa²),
so every frame k is rewritten in dimensionless unknowns

    z = [u (m); λ̃ (L); r̃ (n_res)],   σ = s ∘ u,   λ̂ = λ̃ / γ_k,   R = ρ_k ∘ r̃

with s_j the stress scale of muscle j (its σ_max), ρ_ki the largest muscle contribution to
row i (rows divided by ρ) and γ_kl the column scale of λ̂. Then

    A_k z = rhs_k,   lo_k ≤ u ≤ hi_k,  λ̃ and r̃ free,
    J_int = Σ_j c_kj u_j^p + Σ_i wr_ki |r̃_i|^q,   c_kj = (w_kj s_j)^p / J̄,   wr = w_res ρ^q

where J̄ is the mean cost of one muscle at its stress scale (so J_int = J(σ)/J̄ + w_res Σ|R|^q,
whose minimiser in σ equals that of J). Without reserves each frame's weights are further
divided by their largest value (frames are independent, the minimiser does not change). In
the QP/NLP, muscles of (almost) zero weight (power cost at v ≈ 0) get the tie-breaking weight
TIE_BREAK × the frame's largest weight, which selects one of the (then non-unique) optima and
changes the objective by at most that fraction. Everything about solutions is checked
afterwards on the original, unscaled data.

A problem with a symbolic source (:class:`~symbio.optimize.problem.SymbolicSource`) keeps
it here (``source``), for the NLPs built from it: they take A and rhs from the source's
equations at each frame's θ and these numbers (s, ρ, γ, the cost coefficients) as
parameters — the same scaled problem. The power cost's coefficients depend on θ through
v: c_kj = max(coef_scale_kj |v_j(θ_k)|^p, tie_k), ``coef_scale`` = (A_j s_j)^p / (J̄ · the
frame's normalisation), which is ``coef`` with the velocities taken out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.optimize.cost import Cost
from symbio.optimize.problem import SymbolicSource

#: Relative weight given to zero-weight muscles in the QP/NLP (see ``standardize``).
TIE_BREAK = 1e-8


def stress_scale(sigma_min: np.ndarray, sigma_max: np.ndarray) -> np.ndarray:
    """s (m,): max over frames of σ_max where finite; else the largest finite σ_max of the
    other muscles, else max |σ_min|, else 1."""
    hi = np.where(np.isfinite(sigma_max), np.abs(sigma_max), 0.0).max(axis=0)
    fallback = hi.max() if hi.max() > 0 else max(float(np.abs(
        np.where(np.isfinite(sigma_min), sigma_min, 0.0)).max()), 1.0)
    return np.where(hi > 0, hi, fallback)


@dataclass(eq=False)
class StandardForm:
    cost: Cost
    K: int
    m: int
    L: int
    nr: int
    nres: int
    A: np.ndarray  # (K, nr, nz)
    rhs: np.ndarray  # (K, nr)
    lo: np.ndarray  # (K, nz)
    hi: np.ndarray  # (K, nz)
    s: np.ndarray  # (m,)
    rho: np.ndarray  # (K, nr)
    gam: np.ndarray  # (K, L)
    coef: np.ndarray  # (K, m) cost coefficients (min–max: activation factors s/σ_max)
    wres: np.ndarray  # (K, nres)
    cbar: float
    reserve_weight: float | None
    frame_scale: np.ndarray  # (K,) max(‖rhs‖∞, max_i ρ_ki), for relative tolerances
    tie: np.ndarray  # (K,) the tie-breaking floor of coef (0 for the LP costs)
    coef_scale: np.ndarray | None = None  # (K, m) power cost: coef before max(·, tie) / |v|^p
    source: SymbolicSource | None = None  # the problem's symbolic source (for the NLPs)
    speed_offset: float = 0.0  # power cost: ε v̄ added to |v| (Cost.regularization)

    @property
    def nz(self) -> int:
        return self.m + self.L + self.nres

    @property
    def p(self) -> float:
        return self.cost.p

    def unscale(self, z: np.ndarray):
        """Physical (σ, λ̂ or None, R or None) from z (K, nz)."""
        m, L = self.m, self.L
        sigma = z[:, :m] * self.s
        lam = z[:, m:m + L] / self.gam if L else None
        res = z[:, m + L:] * self.rho if self.nres else None
        return sigma, lam, res

    def subset(self, idx: np.ndarray) -> StandardForm:
        return StandardForm(
            self.cost, len(idx), self.m, self.L, self.nr, self.nres, self.A[idx], self.rhs[idx],
            self.lo[idx], self.hi[idx], self.s, self.rho[idx], self.gam[idx], self.coef[idx],
            self.wres[idx], self.cbar, self.reserve_weight, self.frame_scale[idx],
            self.tie[idx], None if self.coef_scale is None else self.coef_scale[idx],
            None if self.source is None else self.source.subset(idx), self.speed_offset,
        )


def standardize(problem, cost: Cost, reserve: float | None) -> StandardForm:
    cost.check(problem)
    K, m = problem.n_frames, problem.n_muscles
    Bm = problem.muscle_matrix
    nr = Bm.shape[1]
    s = stress_scale(problem.sigma_min, problem.sigma_max)
    Bs = Bm * s  # (K, nr, m)
    rho = np.abs(Bs).max(axis=2)
    Cm = problem.multiplier_matrix()
    L = 0 if Cm is None else Cm.shape[2]
    if L:
        alt = np.abs(Cm).max(axis=2)
        rho = np.where(rho > 0, rho, alt)
    rho = np.where(rho > 0, rho, 1.0)
    blocks = [Bs / rho[:, :, None]]
    gam = np.ones((K, 0))
    if L:
        Cs = Cm / rho[:, :, None]
        gam = np.abs(Cs).max(axis=1)
        gam = np.where(gam > 0, gam, 1.0)
        blocks.append(Cs / gam[:, None, :])
    nres = nr if reserve is not None else 0
    if nres:
        blocks.append(np.broadcast_to(np.eye(nr), (K, nr, nr)))
    A = np.concatenate(blocks, axis=2)
    rhs = problem.rhs / rho
    nz = m + L + nres
    lo = np.full((K, nz), -np.inf)
    hi = np.full((K, nz), np.inf)
    lo[:, :m] = problem.sigma_min / s
    hi[:, :m] = problem.sigma_max / s
    w = cost.weights(problem)
    tie = np.zeros((K, 1))
    coef_scale = None
    speed_offset = 0.0
    if cost.kind == "minmax":
        coef = s / problem.sigma_max
        cbar = 1.0
    else:
        ws = (w * s) ** cost.p
        # the mean weight (of one frame when every frame has the same weights: then J̄ does
        # not depend on which frames are solved together, e.g. a long motion's chunks)
        cbar = float(ws[:1].mean() if np.all(ws == ws[:1]) else ws.mean())
        if not np.isfinite(cbar) or cbar <= 0:
            cbar = 1.0
        denom = np.full((K, 1), cbar)
        if reserve is None:
            # frames are independent: scaling a frame's cost leaves its minimiser unchanged,
            # so every frame gets largest weight 1, divided by its own largest weight (not
            # through J̄: a frame's numbers then do not depend on the frames solved with it);
            # with reserves the weights must stay comparable with the reserve price, so
            # they keep the common scale J̄
            top_ws = ws.max(axis=1, keepdims=True)
            denom = np.where(top_ws > 0, top_ws, cbar)
        coef = ws / denom
        top = coef.max(axis=1, keepdims=True)
        if cost.kind == "power":
            coef_scale = np.broadcast_to((problem.pcsa * s) ** cost.p, (K, m)) / denom
            speed_offset = cost.regularization * float(np.max(np.abs(problem.velocity)))
        if not cost.is_linear:
            # muscles that cost (almost) nothing — power cost at v ≈ 0 — make the optimum
            # non-unique and H singular: their weight is raised to TIE_BREAK × the frame's
            # largest weight. A frame where every weight vanishes has J ≡ 0 (any feasible σ
            # is optimal): there the tie-break is the plain minimum-norm choice, weight 1.
            tie = np.where(top > 0, TIE_BREAK * top, 1.0)
            coef = np.maximum(coef, tie)
    q = 1 if cost.is_linear else 2
    wres = np.zeros((K, nres)) if not nres else float(reserve) * rho**q
    frame_scale = np.maximum(np.abs(problem.rhs).max(axis=1), rho.max(axis=1))
    return StandardForm(
        cost, K, m, L, nr, nres, A, rhs, lo, hi, s, rho, gam, coef, wres, cbar,
        None if reserve is None else float(reserve), frame_scale, tie[:, 0], coef_scale,
        getattr(problem, "source", None), speed_offset,
    )
