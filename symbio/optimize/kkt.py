"""Solver-independent optimality check (Karush–Kuhn–Tucker conditions) per frame.

For the separable costs (any p ≥ 1) the conditions at a solution (σ, λ̂, R) are

    primal       B σ (− Ĉᵀ λ̂) (+ R) = rhs,        σ_min ≤ σ ≤ σ_max
    stationarity ∇J(σ) + Bᵀ ν − μ_lo + μ_hi = 0,   (natural form) Ĉ ν = 0,
                 (reserves) ∇_R [J̄ w Σ|R_i|^q] + ν = 0
    sign         μ_lo, μ_hi ≥ 0, nonzero only on muscles at their bounds

and for min–max (``min t, σ_j/σ_max,j ≤ t``) the σ-rows read Bᵀν + η∘(1/σ_max) − μ_lo + μ_hi = 0
with η ≥ 0 on the muscles at the maximum activation and Σ η = 1 (the LP dual).

Multipliers are *estimated* from the point alone: the active set is read off σ (within
``active_tol``), then ν (free), μ (≥ 0) and η (≥ 0) come from one bounded least-squares fit
(``scipy.optimize.lsq_linear``, BVLS) of the stationarity equations; its residual, relative
to the size of the gradient terms, is the stationarity violation. Nothing here uses the
solvers or the internal scaling of :mod:`symbio.optimize.static`. For the LP criteria the
optimal objective is additionally recomputed with ``scipy.optimize.linprog(method="highs")``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from symbio.optimize.cost import Cost
from symbio.optimize.solution import Solution

__all__ = ["KKTReport", "check_kkt"]


@dataclass(frozen=True, eq=False)
class KKTReport:
    """Per-frame relative violations (NaN for frames that were not checked)."""

    primal: np.ndarray
    bounds: np.ndarray
    stationarity: np.ndarray
    complementarity: np.ndarray
    objective_gap: np.ndarray | None
    max_violation: np.ndarray
    ok: np.ndarray
    checked: np.ndarray
    tol: float
    nu: np.ndarray = field(repr=False)
    mu_lower: np.ndarray = field(repr=False)
    mu_upper: np.ndarray = field(repr=False)

    @property
    def all_ok(self) -> bool:
        """Every checked frame passes (and at least one frame was checked)."""
        return bool(self.checked.any() and np.all(self.ok[self.checked]))

    def summary(self) -> str:
        c = self.checked
        if not c.any():
            return "KKT: no optimal frame to check"
        worst = int(np.nanargmax(np.where(c, self.max_violation, -np.inf)))
        return (f"KKT: {int(np.sum(self.ok[c]))}/{int(c.sum())} frames within {self.tol:g}; "
                f"worst frame {worst}: primal {self.primal[worst]:.2e}, bounds "
                f"{self.bounds[worst]:.2e}, stationarity {self.stationarity[worst]:.2e}, "
                f"complementarity {self.complementarity[worst]:.2e}"
                + ("" if self.objective_gap is None else
                   f", LP objective gap {self.objective_gap[worst]:.2e}"))


def _scale(problem) -> np.ndarray:
    """s_j: σ_max where finite (max over frames), else 1e6 Pa-like fallback from the data."""
    hi = np.where(np.isfinite(problem.sigma_max), np.abs(problem.sigma_max), 0.0).max(axis=0)
    return np.where(hi > 0, hi, hi.max() if hi.max() > 0 else 1.0)


def check_kkt(problem, cost: Cost, solution: Solution, tol: float = 1e-6,
              active_tol: float = 1e-6, reference_lp: bool = True) -> KKTReport:
    """Check the KKT conditions of every optimal frame of ``solution``.

    ``tol`` applies to every relative violation; ``active_tol`` (relative to σ_max) decides
    which muscles count as at a bound. The reserve weight and objective normalisation are
    read from ``solution.info``.
    """
    from scipy.optimize import lsq_linear

    K, m = problem.n_frames, problem.n_muscles
    Bm = problem.muscle_matrix
    nr = Bm.shape[1]
    Cm = problem.multiplier_matrix()
    L = 0 if Cm is None else Cm.shape[2]
    s = _scale(problem)
    lo, hi = problem.sigma_min, problem.sigma_max
    checked = solution.status == "optimal"
    nan = np.full(K, np.nan)
    primal, bnd, stat, comp, gap = nan.copy(), nan.copy(), nan.copy(), nan.copy(), nan.copy()
    nu_all = np.full((K, nr), np.nan)
    mul_lo = np.full((K, m), np.nan)
    mul_hi = np.full((K, m), np.nan)
    w_res = solution.info.get("reserve_weight")
    jbar = float(solution.info.get("objective_scale", 1.0))
    has_res = solution.reserve is not None
    q = 1 if cost.is_linear else 2
    minmax = cost.kind == "minmax"
    for k in np.flatnonzero(checked):
        sig = solution.sigma[k]
        lam = solution.lambda_hat[k] if L else None
        R = solution.reserve[k] if has_res else np.zeros(nr)
        # -- primal -------------------------------------------------------------------
        r = Bm[k] @ sig - problem.rhs[k] + R
        if L:
            r = r + Cm[k] @ lam
        rho = np.abs(Bm[k] * np.where(np.isfinite(hi[k]), hi[k], s)).max(axis=1)
        fscale = max(np.abs(problem.rhs[k]).max(), rho.max(), 1e-300)
        primal[k] = np.abs(r).max() / fscale
        bnd[k] = max(0.0, np.max((lo[k] - sig) / s), np.max((sig - hi[k]) / s))
        # -- stationarity: unknowns y = [ν (nr), μ_lo (A_lo), μ_hi (A_hi), η, ξ] ------------
        a_lo = np.flatnonzero(sig - lo[k] <= active_tol * s)
        a_hi = np.flatnonzero(hi[k] - sig <= active_tol * s)
        rows_sig = np.diag(s) @ Bm[k].T  # (m, nr): s_j ∂/∂σ_j of νᵀBσ
        blocks = [rows_sig]
        lb: list[float] = [-np.inf] * nr
        ub: list[float] = [np.inf] * nr
        E = np.zeros((m, len(a_lo)))
        E[a_lo, np.arange(len(a_lo))] = -s[a_lo]
        blocks.append(E)
        F = np.zeros((m, len(a_hi)))
        F[a_hi, np.arange(len(a_hi))] = s[a_hi]
        blocks.append(F)
        lb += [0.0] * (len(a_lo) + len(a_hi))
        ub += [np.inf] * (len(a_lo) + len(a_hi))
        if minmax:
            act = sig / hi[k]
            t = act.max()
            a_eta = np.flatnonzero(t - act <= active_tol)
            G = np.zeros((m, len(a_eta)))
            G[a_eta, np.arange(len(a_eta))] = s[a_eta] / hi[k, a_eta]
            blocks.append(G)
            lb += [0.0] * len(a_eta)
            ub += [np.inf] * len(a_eta)
            grad = np.zeros(m)
            gref = 1.0
        else:
            grad = s * cost.gradient(problem.subset([k]), sig[None])[0]
            gref = max(np.abs(grad).max(), 1e-300)
        M_sig = np.hstack(blocks)
        ny = M_sig.shape[1]
        rows = [M_sig]
        rhs = [-grad]
        if L:  # λ-rows: Cmᵀ ν = 0, scaled by the column norms of Cm
            cn = np.abs(Cm[k]).max(axis=0)
            cn = np.where(cn > 0, cn, 1.0)
            Ml = np.zeros((L, ny))
            Ml[:, :nr] = (Cm[k] / cn).T * max(np.abs(rows_sig).max(), 1e-300)
            rows.append(Ml)
            rhs.append(np.zeros(L))
        if has_res:  # R-rows, scaled by ρ_i: ρ_i (∇_R + ν_i) = 0
            Mr = np.zeros((nr, ny))
            Mr[:, :nr] = np.diag(rho)
            wr = jbar * float(w_res)
            if q == 2:
                g_r = rho * 2.0 * wr * R
            else:
                zero = np.flatnonzero(np.abs(R) <= 1e-12 * max(fscale, 1.0))
                g_r = rho * wr * np.sign(R)
                g_r[zero] = 0.0
                Xi = np.zeros((nr, len(zero)))  # subgradient of |R_i| at 0: ξ_i ∈ [−1, 1]
                Xi[zero, np.arange(len(zero))] = rho[zero] * wr
                Mr = np.hstack([Mr, Xi])
                for blk in range(len(rows)):
                    rows[blk] = np.hstack([rows[blk], np.zeros((rows[blk].shape[0], len(zero)))])
                lb += [-1.0] * len(zero)
                ub += [1.0] * len(zero)
                ny += len(zero)
            rows.append(Mr)
            rhs.append(-g_r)
            gref = max(gref, np.abs(g_r).max())
        if minmax:  # ∂/∂t: 1 − Σ η = 0
            Mt = np.zeros((1, ny))
            n_eta = len(a_eta)
            start = nr + len(a_lo) + len(a_hi)
            Mt[0, start:start + n_eta] = 1.0
            rows.append(Mt)
            rhs.append(np.array([1.0]))
        M = np.vstack(rows)
        b = np.concatenate(rhs)
        colnorm = np.linalg.norm(M, axis=0)
        colnorm = np.where(colnorm > 0, colnorm, 1.0)
        lbn = np.array(lb) * colnorm
        ubn = np.array(ub) * colnorm
        res = lsq_linear(M / colnorm, b, bounds=(lbn, ubn), method="bvls", tol=1e-14,
                         lsmr_tol=None, max_iter=None)
        y = res.x / colnorm
        stat[k] = np.abs(M @ y - b).max() / gref
        nu = y[:nr]
        mlo = y[nr:nr + len(a_lo)]
        mhi = y[nr + len(a_lo):nr + len(a_lo) + len(a_hi)]
        nu_all[k] = nu
        mul_lo[k] = 0.0
        mul_hi[k] = 0.0
        mul_lo[k, a_lo] = mlo  # multipliers of s_j-scaled rows (J units)
        mul_hi[k, a_hi] = mhi
        slack_lo = (sig[a_lo] - lo[k, a_lo]) / s[a_lo]
        slack_hi = (hi[k, a_hi] - sig[a_hi]) / s[a_hi]
        cvals = np.concatenate([np.abs(mlo) * slack_lo, np.abs(mhi) * slack_hi, [0.0]])
        comp[k] = cvals.max() / gref
        if cost.is_linear and reference_lp:
            gap[k] = _lp_gap(problem, cost, solution, k, s, w_res, jbar)
    parts = [primal, bnd, stat, comp] + ([gap] if cost.is_linear and reference_lp else [])
    maxv = nan.copy()
    if checked.any():
        maxv[checked] = np.nanmax(np.vstack(parts)[:, checked], axis=0)
    ok = checked & (maxv <= tol)
    return KKTReport(primal, bnd, stat, comp, gap if cost.is_linear and reference_lp else None,
                     maxv, ok, checked, tol, nu_all, mul_lo, mul_hi)


def _lp_gap(problem, cost: Cost, solution: Solution, k: int, s, w_res, jbar) -> float:
    """|J_solution − J_linprog| / max(|J_linprog|, 1e-9 J_ref) with J = J(σ) + J̄ w Σ|R|."""
    from scipy.optimize import linprog

    Bm = problem.muscle_matrix[k] * s  # columns in u = σ / s
    nr, m = Bm.shape
    Cm = problem.multiplier_matrix()
    L = 0 if Cm is None else Cm.shape[2]
    has_res = solution.reserve is not None
    w = cost.weights(problem.subset([k]))[0]
    rho = np.abs(Bm).max(axis=1)
    rho = np.where(rho > 0, rho, 1.0)
    cols = [Bm / rho[:, None]]
    c = [w * s if cost.kind != "minmax" else np.zeros(m)]
    bounds = [(lo / sj, hi / sj) for lo, hi, sj in
              zip(problem.sigma_min[k], problem.sigma_max[k], s, strict=True)]
    if L:
        Cs = Cm[k] / rho[:, None]
        cn = np.abs(Cs).max(axis=0)
        cn = np.where(cn > 0, cn, 1.0)
        cols.append(Cs / cn)
        c.append(np.zeros(L))
        bounds += [(None, None)] * L
    if has_res:
        wr = jbar * float(w_res)
        cols += [np.diag(1.0 / rho), -np.diag(1.0 / rho)]
        c += [np.full(nr, wr), np.full(nr, wr)]
        bounds += [(0, None)] * (2 * nr)
    A_eq = np.hstack(cols)
    b_eq = problem.rhs[k] / rho
    c_all = np.concatenate(c)
    A_ub = b_ub = None
    if cost.kind == "minmax":
        nv = A_eq.shape[1]
        A_eq = np.hstack([A_eq, np.zeros((nr, 1))])
        c_all = np.concatenate([c_all, [1.0]])
        A_ub = np.zeros((m, nv + 1))
        A_ub[np.arange(m), np.arange(m)] = s / problem.sigma_max[k]
        A_ub[:, -1] = -1.0
        b_ub = np.zeros(m)
        bounds += [(None, None)]
    cmax = max(np.abs(c_all).max(), 1e-300)
    fun = None
    for opts in ({"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
                 {}):
        res = linprog(c_all / cmax, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq, bounds=bounds,
                      method="highs", options=opts)
        if res.status == 0:
            fun = res.fun * cmax
            break
    if fun is None:
        return np.inf
    j_sol = float(cost.value(problem.subset([k]), solution.sigma[k][None])[0])
    if has_res:
        j_sol += jbar * float(w_res) * float(np.abs(solution.reserve[k]).sum())
    ref = 1.0 if cost.kind == "minmax" else float(np.sum(w * s))  # all muscles at σ_max
    return abs(j_sol - fun) / max(abs(fun), 1e-9 * ref, 1e-300)
