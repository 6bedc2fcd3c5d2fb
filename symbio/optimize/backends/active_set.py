"""QPs (p = 2) of every frame: exact active-set solves.

:func:`active_set`: a primal–dual active-set method per frame in C (:mod:`.c_active_set`),
and for the frames it leaves (or without a C compiler) the same method vectorized over the
frames in NumPy (:func:`active_set_trajectory`: batched dense KKT solves, each frame
certified exactly, singular systems by their minimum-norm solutions); then, for frames
neither certifies, CasADi's sparse interior-point ``ipqp`` + an exact active-set polish
(PROXQP, in :mod:`.conic`, takes the frames the polish rejects) or a per-frame conic solver.
"""

from __future__ import annotations

import numpy as np

from symbio.kernels.native import NativeBuildError
from symbio.optimize.backends._casadi import lazy_casadi
from symbio.optimize.backends.c_active_set import c_active_set
from symbio.optimize.backends.conic import ConicData, _blockdiag_values, _conic_trajectory

ca = lazy_casadi(globals())


def _kkt_fixed(data: ConicData, act_lo: np.ndarray, act_hi: np.ndarray):
    """Solve, for every frame, the equality-constrained KKT system with the variables in
    ``act_lo`` / ``act_hi`` fixed at their bounds:  [H_F Aᵀ; A 0] [z; ν] = [−g_F; rhs] (rows of
    fixed variables replaced by z_j = bound) — one batched dense solve (a frame whose system
    is singular gets NaN). Returns z (K, nz) and grad = Hz + g + Aᵀν (= μ_lo − μ_hi)."""
    if np.all(data.h > 0):  # H positive definite (the joint form): the Schur complement
        z, nu, singular = _kkt_schur(data, act_lo, act_hi)
        if singular.any():  # those frames by the full system (a choice made per frame)
            k = np.flatnonzero(singular)
            z[k], nu[k] = _kkt_full_solution(data.subset(k), act_lo[k], act_hi[k])
    else:
        z, nu = _kkt_full_solution(data, act_lo, act_hi)
    grad = data.h * z + data.g + np.einsum("kin,ki->kn", data.A, nu)
    return z, grad


def _kkt_full_solution(data: ConicData, act_lo: np.ndarray, act_hi: np.ndarray):
    """(z, ν) of the KKT systems of :func:`_kkt_fixed`, each frame's (nz + rows)² system
    solved on its own terms: a frame whose matrix is singular gets its minimum-norm
    solution, kept only where the system is consistent (else NaN)."""
    K, rows, nz = data.K, data.rows, data.nz
    lo, hi = data.lbx, data.ubx
    fixed = act_lo | act_hi
    n = nz + rows
    M = np.zeros((K, n, n))
    idx = np.arange(nz)
    M[:, idx, idx] = np.where(fixed, 1.0, data.h)
    M[:, :nz, nz:] = np.where(fixed[:, :, None], 0.0, data.A.transpose(0, 2, 1))
    M[:, nz:, :nz] = data.A
    rhs = np.zeros((K, n))
    rhs[:, :nz] = np.where(act_lo, lo, np.where(act_hi, hi, 0.0)) - np.where(fixed, 0.0, data.g)
    rhs[:, nz:] = data.lba
    try:
        sol = np.linalg.solve(M, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        # some frame singular (e.g. fewer free variables than rows: ν not unique): the
        # others solved as they are; the singular ones (an exact zero pivot, as det finds
        # it) by their minimum-norm solutions, kept only where the system is consistent
        # (then z is still determined)
        singular = np.linalg.det(M) == 0.0
        sol = np.empty((K, n))
        ok = np.flatnonzero(~singular)
        if ok.size:
            sol[ok] = np.linalg.solve(M[ok], rhs[ok, :, None])[..., 0]
        k = np.flatnonzero(singular)
        Mk, rk = M[k], rhs[k]
        sk = (np.linalg.pinv(Mk, rcond=1e-13) @ rk[..., None])[..., 0]
        scale = np.abs(Mk).max(axis=(1, 2)) * np.abs(sk).max(axis=1) + np.abs(rk).max(axis=1)
        with np.errstate(invalid="ignore"):
            bad = ~(np.abs(np.einsum("kij,kj->ki", Mk, sk) - rk).max(axis=1)
                    <= 1e-12 * np.maximum(scale, 1.0))
        sk[bad] = np.nan
        sol[k] = sk
    return sol[:, :nz], sol[:, nz:]


def _kkt_schur(data: ConicData, act_lo: np.ndarray, act_hi: np.ndarray):
    """:func:`_kkt_fixed` for a positive diagonal H by its Schur complement: with W = H_F⁻¹
    (0 on the fixed variables) and z_X the fixed variables at their bounds, the free ones
    are z_F = −W (g + Aᵀν) and the equations A z = rhs give  (A W Aᵀ) ν = A z_X − rhs − A W g,
    a rows × rows system per frame (2 × 2 for two degrees of freedom; solved in closed form
    up to 2 rows) instead of (nz + rows)². Returns (z, ν, singular): ``singular`` (K,)
    flags the frames whose A W Aᵀ is (nearly) singular — fewer free variables than rows —,
    for the full system to decide."""
    A, g = data.A, data.g
    w = np.where(act_lo | act_hi, 0.0, 1.0 / data.h)
    z_x = np.where(act_lo, data.lbx, np.where(act_hi, data.ubx, 0.0))
    S = np.einsum("kij,kj,klj->kil", A, w, A)
    r = np.einsum("kij,kj->ki", A, z_x - w * g) - data.lba
    rows = data.rows
    with np.errstate(divide="ignore", invalid="ignore"):
        if rows == 1:
            det = S[:, 0, 0]
            nu = r / det[:, None]
        elif rows == 2:
            a, b, c, d = S[:, 0, 0], S[:, 0, 1], S[:, 1, 0], S[:, 1, 1]
            det = a * d - b * c
            nu = np.stack([d * r[:, 0] - b * r[:, 1], a * r[:, 1] - c * r[:, 0]], axis=1)
            nu /= det[:, None]
        else:
            det = np.linalg.det(S)
            nu = np.zeros_like(r)
            good = det != 0.0
            nu[good] = np.linalg.solve(S[good], r[good, :, None])[..., 0]
        # singular (or nearly): relative to the size of S's entries
        scale = np.abs(S).max(axis=(1, 2)) ** rows
        singular = ~(np.abs(det) > 1e-13 * scale)
    nu[singular] = 0.0
    z = z_x - w * (g + np.einsum("kin,ki->kn", A, nu))
    return z, nu, singular


def _certify(data: ConicData, z, grad, act_lo, act_hi, tol: float) -> np.ndarray:
    """Per frame: free variables within their bounds and multipliers of the fixed ones of the
    right sign, i.e. (z, ν, μ) satisfies the KKT conditions: z is the optimum."""
    lo, hi = data.lbx, data.ubx
    fixed = act_lo | act_hi
    gscale = np.maximum(np.abs(grad).max(axis=1, keepdims=True), 1.0)
    btol = max(tol, 1e-12)
    with np.errstate(invalid="ignore"):
        ok_b = np.all(fixed | ((z >= lo - btol) & (z <= hi + btol)), axis=1)
        ok_m = np.all(np.where(act_lo, grad >= -btol * gscale, True)
                      & np.where(act_hi, grad <= btol * gscale, True), axis=1)
    return ok_b & ok_m & np.all(np.isfinite(z), axis=1)


def polish(data: ConicData, x: np.ndarray, lam_x: np.ndarray, tol: float):
    """Exact active-set refinement of an interior-point QP solution (as OSQP's "polish").

    The active bounds are read off (slack < multiplier); with them fixed, each frame's KKT
    system  [H_F Aᵀ; A 0] [z; ν] = [0; rhs]  (rows of fixed variables replaced by z_j = bound)
    is solved exactly — one batched dense solve over all frames. A frame is accepted when the
    free variables are within their bounds and the multipliers of the fixed ones have the right
    sign: then (z, ν, μ) satisfies the KKT conditions exactly, i.e. z is the optimum.
    Returns z (K, nz) and the per-frame acceptance flags."""
    lo, hi = data.lbx, data.ubx
    act_lo = np.isfinite(lo) & ((x - lo) < -lam_x)
    act_hi = np.isfinite(hi) & ((hi - x) < lam_x) & ~act_lo
    z, grad = _kkt_fixed(data, act_lo, act_hi)
    ok = _certify(data, z, grad, act_lo, act_hi, tol)
    return np.clip(z, lo, hi), ok


#: Iteration cap of :func:`active_set_trajectory` (frames not certified by then are left to
#: the caller's fallback).
ACTIVE_SET_MAX_ITER = 40


def active_set_trajectory(data: ConicData, tol: float, max_iter: int = ACTIVE_SET_MAX_ITER,
                          start: tuple[np.ndarray, np.ndarray] | None = None):
    """Block-diagonal QP solved by a primal–dual active-set method (Hintermüller–Ito–Kunisch),
    vectorized over the blocks (frames) with batched dense KKT solves.

    Starting with every bound inactive (or with the sets ``start`` = (at lower, at upper)
    masks (K, nz)), each iteration solves the KKT system of every pending
    frame with its current active set fixed (:func:`_kkt_fixed`); a frame whose point passes
    the exact certificate of :func:`polish` is done, otherwise its set is updated (a fixed
    bound stays active iff its multiplier has the right sign, a free variable out of its box is
    fixed at the violated bound). Frames still pending after ``max_iter`` iterations, cycling
    or with a singular KKT system are reported as not solved (success False).
    Returns z (K, nz), per-frame success and the number of iterations."""
    K, nz = data.K, data.nz
    lo, hi = data.lbx, data.ubx
    fin_lo, fin_hi = np.isfinite(lo), np.isfinite(hi)
    z = np.full((K, nz), np.nan)
    ok = np.zeros(K, bool)
    pend = np.arange(K)
    sub = data
    if start is None:
        a_lo = np.zeros((K, nz), bool)
        a_hi = np.zeros((K, nz), bool)
    else:
        a_lo = start[0] & fin_lo
        a_hi = start[1] & fin_hi & ~a_lo
    it = 0
    while pend.size and it < max_iter:
        it += 1
        zp, grad = _kkt_fixed(sub, a_lo, a_hi)
        okp = _certify(sub, zp, grad, a_lo, a_hi, tol)
        done = pend[okp]
        z[done] = zp[okp]
        ok[done] = True
        with np.errstate(invalid="ignore"):
            free = ~(a_lo | a_hi)
            lo_s, hi_s = sub.lbx, sub.ubx
            n_lo = (fin_lo[pend] & ((a_lo & (grad > 0)) | (free & (zp < lo_s))))
            n_hi = (fin_hi[pend] & ((a_hi & (grad < 0)) | (free & (zp > hi_s)))) & ~n_lo
        changed = np.any((n_lo != a_lo) | (n_hi != a_hi), axis=1)
        keep = ~okp & changed & np.all(np.isfinite(zp), axis=1)
        z[pend[~okp & ~keep]] = zp[~okp & ~keep]
        pend = pend[keep]
        if not pend.size:
            break
        if not keep.all():
            sub = data.subset(pend)
        a_lo, a_hi = n_lo[keep], n_hi[keep]
    return np.clip(z, lo, hi), ok, it


def active_set(data: ConicData, tol: float, max_iter: int = ACTIVE_SET_MAX_ITER,
               start: tuple[np.ndarray, np.ndarray] | None = None):
    """Every frame by the active-set method: in C (:func:`~.c_active_set.c_active_set`)
    where its library can be built, then by the NumPy version
    (:func:`active_set_trajectory`) on the frames C does not certify — singular KKT
    systems, which NumPy solves by their minimum-norm solutions, or no C compiler.
    ``start``: initial (at lower, at upper) masks (K, nz), as for both engines.

    Returns z (K, nz), per-frame success, per-frame iterations (-1 where NumPy solved the
    frame) and the number of frames each engine certified ({"c": …, "numpy": …})."""
    K = data.K
    engines = {"c": 0, "numpy": 0}
    try:
        z, ok, its = c_active_set(data, tol, max_iter, start)
    except NativeBuildError:
        z, ok, its = np.full((K, data.nz), np.nan), np.zeros(K, bool), np.full(K, -1)
    engines["c"] = int(ok.sum())
    if not ok.all():
        bad = np.flatnonzero(~ok)
        sub = data if bad.size == K else data.subset(bad)
        st = None if start is None else (start[0][bad], start[1][bad])
        zb, okb, _ = active_set_trajectory(sub, tol, max_iter, st)
        z[bad], ok[bad], its[bad] = zb, okb, -1
        engines["numpy"] = int(okb.sum())
    return z, ok, its, engines


#: Proximal weight put on zero-cost variables (the natural form's λ̃) for the interior-point
#: stage only: ipqp does not converge with a singular H; the polish uses the true H.
IPQP_PROX = 1e-6


def ipqp_polished_trajectory(data: ConicData, tol: float):
    """Trajectory QP by CasADi's sparse interior-point QP (ipqp) + :func:`polish`.

    The interior-point stage sees H + IPQP_PROX on zero diagonal entries (only to identify the
    active set); the polish then solves the exact KKT system of the true problem and certifies
    each frame. Returns x (K, nz), per-frame success, iterations (-1: not reported)."""
    K, rows, nz = data.K, data.rows, data.nz
    F = _conic_trajectory("ipqp", K, rows, nz, True, tol)
    h_ip = np.where(data.h > 0, data.h, IPQP_PROX)
    args = {
        "g": data.g.ravel(), "h": ca.DM(F.sparsity_in("h"), ca.DM(h_ip.ravel())),
        "a": ca.DM(F.sparsity_in("a"), ca.DM(_blockdiag_values(data.A))),
        "lba": data.lba.ravel(), "uba": data.uba.ravel(),
        "lbx": data.lbx.ravel(), "ubx": data.ubx.ravel(),
    }
    res = F(**args)
    x = np.asarray(res["x"]).ravel().reshape(K, nz)
    lam = np.asarray(res["lam_x"]).ravel().reshape(K, nz)
    if not np.all(np.isfinite(x)):
        return x, np.zeros(K, bool), -1
    z, ok = polish(data, x, lam, tol)
    return z, ok, -1
