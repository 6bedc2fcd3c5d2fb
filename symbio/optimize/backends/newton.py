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
accepted below ``tol`` × ‖∇J(z)‖∞ (a frame whose step falls below ``step_tol`` × ‖z‖∞
without that is left unsolved). Where the cost is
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


def _power(a: np.ndarray, q: float) -> np.ndarray:
    """a**q for a ≥ 0, by multiplications for the small integer powers (np.power is some
    ten times slower)."""
    if q == 0.0:
        return np.ones_like(a)
    if q == 1.0:
        return a
    if q == 2.0:
        return a * a
    if q == 3.0:
        return a * a * a
    return a ** q


class _Cost:
    """J, ∇J and the model's H of the standard form's cost on a set of frames (their
    coefficients taken once)."""

    def __init__(self, std: StandardForm, idx: np.ndarray) -> None:
        self.m, self.L, self.p, self.nres = std.m, std.L, std.p, std.nres
        self.c = std.coef[idx]
        self.w = std.wres[idx] if std.nres else None

    def subset(self, keep: np.ndarray) -> _Cost:
        out = object.__new__(_Cost)
        out.m, out.L, out.p, out.nres = self.m, self.L, self.p, self.nres
        out.c = self.c[keep]
        out.w = None if self.w is None else self.w[keep]
        return out

    def value(self, z: np.ndarray, rows=slice(None)) -> np.ndarray:
        m, L = self.m, self.L
        J = np.sum(self.c[rows] * _power(np.abs(z[:, :m]), self.p), axis=1)
        if self.nres:
            r = z[:, m + L:]
            J = J + np.sum(self.w[rows] * r * r, axis=1)
        return J

    def gradient(self, z: np.ndarray) -> np.ndarray:
        m, L, p = self.m, self.L, self.p
        u = z[:, :m]
        grad = np.zeros_like(z)
        grad[:, :m] = p * self.c * _power(np.abs(u), p - 1.0) * np.sign(u)
        if self.nres:
            grad[:, m + L:] = 2.0 * self.w * z[:, m + L:]
        return grad

    def model(self, z: np.ndarray):
        """(H diagonal, g, ∇J) of the second-order model at z."""
        m, L, p = self.m, self.L, self.p
        grad = self.gradient(z)
        h = np.zeros_like(z)
        h[:, :m] = p * (p - 1.0) * self.c * _power(np.maximum(np.abs(z[:, :m]), DELTA),
                                                      p - 2.0)
        if self.nres:
            h[:, m + L:] = 2.0 * self.w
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
    cost = _Cost(std, pend)
    A, rhs, lo, hi = std.A[pend], std.rhs[pend], std.lo[pend], std.hi[pend]
    fin_lo, fin_hi = np.isfinite(lo), np.isfinite(hi)
    for it in range(1, max_iter + 1):
        if not pend.size:
            break
        h, g, grad = cost.model(zc)
        start = (fin_lo & (zc <= lo), fin_hi & (zc >= hi))
        zn, okq, _, _ = active_set(ConicData(h, g, A, rhs, rhs, lo, hi), tol, start=start)
        d = zn - zc
        size = np.abs(d).max(axis=1) / np.maximum(np.abs(zc).max(axis=1), _TINY)
        # the cost's KKT conditions at zn: the QP's hold for the model's gradient
        # g + H zn = ∇J(zc) + H d, so ∇J(zn) + Aᵀν − μ = ∇J(zn) − ∇J(zc) − H d exactly
        grad_n = cost.gradient(zn)
        kkt = np.abs(grad_n - grad - h * d).max(axis=1)
        kkt_scale = np.maximum(np.abs(grad_n).max(axis=1), _TINY)
        done = okq & (kkt <= tol * kkt_scale)
        # (a step below step_tol that leaves a larger residual — 1 < p < 2, where ∇J is not
        # Lipschitz at u = 0 and an iterate can oscillate there — is not accepted: the
        # frame ends unsolved after max_iter and goes to the fallback)
        stalled = okq & ~done & (size <= step_tol)
        its[pend] = it
        z[pend[done]] = zn[done]
        ok[pend[done]] = True
        # the others: a backtracking line search on J along the (feasible) step
        go = okq & ~done & ~stalled & np.all(np.isfinite(d), axis=1)
        if not go.any():
            break
        J0 = cost.value(zc)
        slope = np.sum(grad * d, axis=1)
        t = np.ones(pend.size)
        todo = go.copy()
        for _ in range(30):
            if not todo.any():
                break
            k = np.flatnonzero(todo)
            Jt = cost.value(zc[k] + t[k, None] * d[k], k)
            good = Jt <= J0[k] + 1e-4 * t[k] * np.minimum(slope[k], 0.0) + 1e-15 * np.abs(J0[k])
            todo[k[good]] = False
            t[k[~good]] *= 0.5
        go &= ~todo
        zc = np.clip(zc + t[:, None] * d, lo, hi)
        if not go.all():  # the frames still pending
            pend, zc, cost = pend[go], zc[go], cost.subset(go)
            A, rhs, lo, hi = A[go], rhs[go], lo[go], hi[go]
            fin_lo, fin_hi = fin_lo[go], fin_hi[go]
    return z, ok, its
