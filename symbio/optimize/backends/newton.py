"""Smooth costs other than p = 2 (Σ c_j |u_j|^p + Σ wr_i r̃_i², eqs. 22–24 with p ≠ 2) by
Newton's method on the muscle-sharing problem, each step an exact QP solved by the
active-set method (:func:`.active_set.active_set`, in C where it can be built): a
sequential QP with the cost's own Hessian, batched over frames.

At z_k the step solves the QP of the second-order model of the cost,

    min ½ zᵀ H_k z + g_kᵀ z   s.t.  A z = rhs,  lo ≤ z ≤ hi,
    H_k = diag(p (p − 1) c max(|u|, δ)^{p−2}; 0; 2 wr),   g_k = ∇J(z_k) − H_k z_k,

from the active set of z_k; a backtracking line search on J (every iterate is feasible)
keeps J decreasing. A frame is done when the QP's certificate (free variables inside their
bounds, multipliers of the fixed ones of the right sign) holds for the cost too: at the QP's
solution z the cost's stationarity residual is exactly ∇J(z) − ∇J(z_k) − H_k (z − z_k),
accepted below ``tol`` × ‖∇J(z)‖∞ (or a step below ``step_tol`` × ‖z‖∞). Where the cost is
flat — p > 2 and a muscle whose optimum is σ = 0 with a zero multiplier — its σ is
determined only to that residual, as with any solver of the same tolerance. The floor δ
on |u| keeps H finite (1 < p < 2) and positive (p > 2) at u = 0; it changes the steps, not
the solution. Frames that do not converge in
``max_iter`` steps are reported unsolved (the caller's fallback, IPOPT, takes them).

>>> import numpy as np
>>> from symbio.optimize import Cost, JointProblem
>>> from symbio.optimize._standard import standardize
>>> # min u1³ + u2³  s.t.  u1 + u2 = 1 (in units of σ_max): u = (0.5, 0.5)
>>> pb = JointProblem(B=[[[1e-4, 1e-4]]], tau=[[1e2]], pcsa=[1e-4, 1e-4],
...                   sigma_min=0.0, sigma_max=1e6)
>>> z, ok, its = newton_active_set(standardize(pb, Cost("stress", 3), None), 1e-10)
>>> np.round(z, 12).tolist(), ok.tolist()
([[0.5, 0.5]], [True])
"""

from __future__ import annotations

import numpy as np

from symbio.optimize._standard import StandardForm
from symbio.optimize.backends.active_set import active_set
from symbio.optimize.backends.conic import ConicData

__all__ = ["NEWTON_MAX_ITER", "newton_active_set"]

#: Newton steps per frame before it is left to the fallback
NEWTON_MAX_ITER = 60

#: floor of |u| in the Hessian (u is σ / σ_max)
DELTA = 1e-6

_TINY = 1e-300


def _cost(std: StandardForm, z: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """J(z) per frame (the standard form's scaled cost)."""
    m, L = std.m, std.L
    J = np.sum(std.coef[idx] * np.abs(z[:, :m]) ** std.p, axis=1)
    if std.nres:
        J = J + np.sum(std.wres[idx] * z[:, m + L:] ** 2, axis=1)
    return J


def _model(std: StandardForm, z: np.ndarray, idx: np.ndarray):
    """(H diagonal, g, ∇J) of the second-order model at z (frames ``idx``)."""
    m, L, p = std.m, std.L, std.p
    c = std.coef[idx]
    u = z[:, :m]
    a = np.abs(u)
    grad = np.zeros_like(z)
    h = np.zeros_like(z)
    grad[:, :m] = p * c * a ** (p - 1.0) * np.sign(u)
    h[:, :m] = p * (p - 1.0) * c * np.maximum(a, DELTA) ** (p - 2.0)
    if std.nres:
        w = std.wres[idx]
        grad[:, m + L:] = 2.0 * w * z[:, m + L:]
        h[:, m + L:] = 2.0 * w
    return h, grad - h * z, grad


def newton_active_set(std: StandardForm, tol: float, max_iter: int = NEWTON_MAX_ITER,
                      step_tol: float = 1e-12):
    """Every frame of ``std`` (a smooth separable cost, p > 1) by Newton steps, each an
    exact QP (:func:`~.active_set.active_set`). Returns z (K, nz), per-frame success and
    the number of Newton steps per frame."""
    K, nz = std.K, std.nz
    if std.cost.is_linear or std.cost.kind == "minmax":
        raise ValueError("newton_active_set takes the smooth costs (p > 1)")
    z = np.full((K, nz), np.nan)
    ok = np.zeros(K, bool)
    its = np.zeros(K, int)
    # start: the QP with the cost's coefficients at p = 2 (a feasible point near the optimum)
    h0 = np.concatenate([2.0 * std.coef, np.zeros((K, std.L)), 2.0 * std.wres], axis=1)
    data = ConicData(h0, np.zeros((K, nz)), std.A, std.rhs, std.rhs, std.lo, std.hi)
    zk, okk, _, _ = active_set(data, tol)
    pend = np.flatnonzero(okk)
    zc = zk[pend]
    lo_all, hi_all = std.lo, std.hi
    for it in range(1, max_iter + 1):
        if not pend.size:
            break
        lo, hi = lo_all[pend], hi_all[pend]
        h, g, grad = _model(std, zc, pend)
        start = (np.isfinite(lo) & (zc <= lo), np.isfinite(hi) & (zc >= hi))
        sub = ConicData(h, g, std.A[pend], std.rhs[pend], std.rhs[pend], lo, hi)
        zn, okq, _, _ = active_set(sub, tol, start=start)
        d = zn - zc
        size = np.abs(d).max(axis=1) / np.maximum(np.abs(zc).max(axis=1), _TINY)
        # the cost's KKT conditions at zn: the QP's hold for the model's gradient
        # g + H zn = ∇J(zc) + H d, so ∇J(zn) + Aᵀν − μ = ∇J(zn) − ∇J(zc) − H d exactly
        grad_n = _model(std, zn, pend)[2]
        kkt = np.abs(grad_n - grad - h * d).max(axis=1)
        kkt_scale = np.maximum(np.abs(grad_n).max(axis=1), _TINY)
        done = okq & ((size <= step_tol) | (kkt <= tol * kkt_scale))
        its[pend] = it
        z[pend[done]] = zn[done]
        ok[pend[done]] = True
        # the others: a backtracking line search on J along the (feasible) step
        go = okq & ~done & np.all(np.isfinite(d), axis=1)
        J0 = _cost(std, zc, pend)
        slope = np.sum(grad * d, axis=1)
        t = np.ones(pend.size)
        todo = go.copy()
        for _ in range(30):
            if not todo.any():
                break
            k = np.flatnonzero(todo)
            Jt = _cost(std, zc[k] + t[k, None] * d[k], pend[k])
            good = Jt <= J0[k] + 1e-4 * t[k] * np.minimum(slope[k], 0.0) + 1e-15 * np.abs(J0[k])
            todo[k[good]] = False
            t[k[~good]] *= 0.5
        go &= ~todo
        zc = np.clip(zc + t[:, None] * d, lo, hi)
        keep = go
        pend, zc = pend[keep], zc[keep]
    return z, ok, its
