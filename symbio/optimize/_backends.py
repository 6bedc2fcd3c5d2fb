"""CasADi solvers for the standard form (see ``_standard``), built once and cached.

Three problem classes, each in a per-frame and a trajectory (block-diagonal) variant:

* LP   (p = 1, min–max): ``casadi.conic`` with HiGHS (H = 0). Per frame: one mapped
  Function evaluated over all frames in a single call. Trajectory: one sparse LP.
* QP   (p = 2): per frame, DAQP (dual active set, dense, needs H ≻ 0) or qpOASES (H ⪰ 0:
  natural form), mapped over frames; trajectory: a primal–dual active-set method vectorized
  over the diagonal blocks (batched dense KKT solves, each frame certified exactly), then
  CasADi's sparse interior-point ``ipqp`` + an exact active-set polish for frames it leaves,
  and PROXQP (sparse) for frames the polish rejects.
* NLP  (other p): IPOPT (exact Hessian, bound_relax_factor = 0); per frame in a Python loop
  warm-started from the previous frame; trajectory: one sparse NLP.

Every builder returns plain numbers; success flags are ``None`` where the (batched) call
cannot report them — callers verify every frame on the original data anyway.
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from symbio.optimize._standard import StandardForm


class _LazyCasadi:
    """``casadi`` imported on first use: importing symbio.optimize (problems, costs, the
    pseudoinverse) must not load CasADi, which cannot share a process with ``opensim``
    (DESIGN.md)."""

    def __getattr__(self, name):
        import casadi

        globals()["ca"] = casadi
        return getattr(casadi, name)


ca = _LazyCasadi()

QP_PLUGINS = ("daqp", "qpoases", "proxqp", "osqp", "highs", "ipqp")
LP_PLUGINS = ("highs",)
NLP_PLUGINS = ("ipopt", "sqpmethod")


# ----------------------------------------------------------------------------- helpers
@contextlib.contextmanager
def quiet_stdout():
    """Silence C-level stdout (qpOASES prints a banner when created)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, ValueError, OSError):
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), fd)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


def _blockdiag_sparsity(K: int, r: int, c: int) -> ca.Sparsity:
    """K dense r×c blocks on the diagonal; CSC values in order (k, column, row)."""
    colind = (np.arange(K * c + 1) * r).tolist()
    rows = (np.arange(K)[:, None, None] * r + np.zeros((1, c, 1), int)
            + np.arange(r)[None, None, :]).ravel().tolist()
    return ca.Sparsity(K * r, K * c, colind, rows)


def _blockdiag_values(A: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(A.transpose(0, 2, 1)).ravel()


def conic_options(plugin: str, tol: float) -> dict:
    if plugin == "daqp":
        return {"daqp": {"primal_tol": max(tol, 1e-12), "dual_tol": max(tol, 1e-12)}}
    if plugin == "qpoases":
        return {"printLevel": "none"}
    if plugin == "proxqp":
        return {"proxqp": {"eps_abs": min(tol, 1e-10), "eps_rel": 0.0, "max_iter": 100000,
                           "backend": "sparse"}}
    if plugin == "osqp":
        return {"osqp": {"verbose": False, "eps_abs": tol, "eps_rel": tol, "polish": True,
                         "max_iter": 200000}}
    if plugin == "ipqp":
        return {"print_iter": False, "print_header": False, "print_info": False,
                "constr_viol_tol": tol, "dual_inf_tol": tol}
    if plugin == "highs":
        t = max(tol, 1e-10)  # HiGHS rejects feasibility tolerances below 1e-10
        return {"highs": {"output_flag": False, "primal_feasibility_tolerance": t,
                          "dual_feasibility_tolerance": t}}
    raise ValueError(f"unknown conic plugin {plugin!r}")


#: IPOPT's ``tol`` is this factor times the user tolerance (1e-12 at the default 1e-10): with
#: p > 2 a muscle near σ = 0 has almost no curvature, and IPOPT at 1e-10 leaves relative
#: stationarity errors ~1e-5 on such frames (seen with check_kkt), at 1e-12 ~1e-9.
IPOPT_TOL_FACTOR = 1e-2


def ipopt_options(tol: float, warm: bool = False, mu_strategy: str = "adaptive") -> dict:
    t = tol * IPOPT_TOL_FACTOR
    opts = {
        "print_time": False,
        "error_on_fail": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.tol": t,
        "ipopt.constr_viol_tol": t,
        "ipopt.bound_relax_factor": 0.0,  # bounds hold exactly (DESIGN.md)
        "ipopt.hessian_approximation": "exact",
        "ipopt.mu_strategy": mu_strategy,
        "ipopt.max_iter": 3000,
    }
    if warm:
        opts.update({"ipopt.warm_start_init_point": "yes",
                     "ipopt.warm_start_bound_push": 1e-9,
                     "ipopt.warm_start_mult_bound_push": 1e-9,
                     "ipopt.mu_init": 1e-6})
    return opts


def sqp_options(tol: float) -> dict:
    return {
        "qpsol": "qpoases",
        "qpsol_options": {"printLevel": "none", "error_on_fail": False},
        "print_header": False, "print_iteration": False, "print_status": False,
        "print_time": False, "error_on_fail": False, "max_iter": 200,
        "tol_pr": tol, "tol_du": tol, "convexify_strategy": "regularize",
    }


# ------------------------------------------------------------------ problem data layouts
@dataclass(eq=False)
class ConicData:
    """Per-frame arrays of ``min ½zᵀdiag(h)z + gᵀz  s.t. lba ≤ A z ≤ uba, lbx ≤ z ≤ ubx``."""

    h: np.ndarray | None  # (K, nz) diagonal of H, None for an LP
    g: np.ndarray  # (K, nz)
    A: np.ndarray  # (K, rows, nz)
    lba: np.ndarray
    uba: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray

    @property
    def K(self) -> int:
        return self.A.shape[0]

    @property
    def rows(self) -> int:
        return self.A.shape[1]

    @property
    def nz(self) -> int:
        return self.A.shape[2]

    def subset(self, idx) -> ConicData:
        return ConicData(None if self.h is None else self.h[idx], self.g[idx], self.A[idx],
                         self.lba[idx], self.uba[idx], self.lbx[idx], self.ubx[idx])


def qp_data(std: StandardForm) -> ConicData:
    K, L = std.K, std.L
    h = np.concatenate([2.0 * std.coef, np.zeros((K, L)), 2.0 * std.wres], axis=1)
    return ConicData(h, np.zeros((K, std.nz)), std.A, std.rhs, std.rhs, std.lo, std.hi)


def lp_data(std: StandardForm) -> ConicData:
    """LP layout z_lp = [u; λ̃; r̃⁺; r̃⁻; (t)]: reserves split so that |R| is linear; min–max
    adds t with rows  a_j u_j − t ≤ 0."""
    K, m, L, nr, nres = std.K, std.m, std.L, std.nr, std.nres
    mm = std.cost.kind == "minmax"
    nzl = m + L + 2 * nres + (1 if mm else 0)
    rows = nr + (m if mm else 0)
    A = np.zeros((K, rows, nzl))
    A[:, :nr, :m + L] = std.A[:, :, :m + L]
    if nres:
        A[:, :nr, m + L:m + L + nres] = np.eye(nr)
        A[:, :nr, m + L + nres:m + L + 2 * nres] = -np.eye(nr)
    g = np.zeros((K, nzl))
    lba = np.zeros((K, rows))
    uba = np.zeros((K, rows))
    lba[:, :nr] = std.rhs
    uba[:, :nr] = std.rhs
    if mm:
        idx = np.arange(m)
        A[:, nr + idx, idx] = std.coef
        A[:, nr:, -1] = -1.0
        lba[:, nr:] = -np.inf
        g[:, -1] = 1.0
    else:
        g[:, :m] = std.coef
    if nres:
        g[:, m + L:m + L + nres] = std.wres
        g[:, m + L + nres:m + L + 2 * nres] = std.wres
    lbx = np.full((K, nzl), -np.inf)
    ubx = np.full((K, nzl), np.inf)
    lbx[:, :m] = std.lo[:, :m]
    ubx[:, :m] = std.hi[:, :m]
    lbx[:, m + L:m + L + 2 * nres] = 0.0
    return ConicData(None, g, A, lba, uba, lbx, ubx)


def lp_unpack(std: StandardForm, x: np.ndarray) -> np.ndarray:
    m, L, nres = std.m, std.L, std.nres
    z = x[:, :m + L]
    if nres:
        z = np.concatenate(
            [z, x[:, m + L:m + L + nres] - x[:, m + L + nres:m + L + 2 * nres]], axis=1)
    return z


def phase1_data(std: StandardForm) -> ConicData:
    """min t  s.t. |ρ_i (A_i z − rhs_i)| ≤ ρ̄ t, bounds on u; z = [u; λ̃] (no reserves).
    The least achievable ‖residual‖∞ is ρ̄ t."""
    K, m, L, nr = std.K, std.m, std.L, std.nr
    nzl = m + L + 1
    A0 = std.A[:, :, :m + L]
    d = std.rho.max(axis=1, keepdims=True) / std.rho  # (K, nr)
    A = np.zeros((K, 2 * nr, nzl))
    A[:, :nr, :m + L] = A0
    A[:, :nr, -1] = -d
    A[:, nr:, :m + L] = A0
    A[:, nr:, -1] = d
    lba = np.concatenate([np.full((K, nr), -np.inf), std.rhs], axis=1)
    uba = np.concatenate([std.rhs, np.full((K, nr), np.inf)], axis=1)
    g = np.zeros((K, nzl))
    g[:, -1] = 1.0
    lbx = np.full((K, nzl), -np.inf)
    ubx = np.full((K, nzl), np.inf)
    lbx[:, :m] = std.lo[:, :m]
    ubx[:, :m] = std.hi[:, :m]
    lbx[:, -1] = 0.0
    return ConicData(None, g, A, lba, uba, lbx, ubx)


# --------------------------------------------------------------------- conic solvers
@lru_cache(maxsize=64)
def _conic_single(plugin: str, nz: int, rows: int, has_h: bool, tol: float) -> ca.Function:
    hs = ca.Sparsity.diag(nz) if has_h else ca.Sparsity(nz, nz)
    opts = dict(conic_options(plugin, tol), error_on_fail=False)
    with quiet_stdout():
        return ca.conic("frame_" + plugin, plugin, {"h": hs, "a": ca.Sparsity.dense(rows, nz)},
                        opts)


@lru_cache(maxsize=64)
def _conic_mapped(plugin: str, nz: int, rows: int, has_h: bool, tol: float, K: int):
    return _conic_single(plugin, nz, rows, has_h, tol).map(K)


@lru_cache(maxsize=32)
def _hdiag_sparsity(nz: int, K: int) -> ca.Sparsity:
    return ca.repmat(ca.Sparsity.diag(nz), 1, K)


def conic_frames(plugin: str, data: ConicData, tol: float) -> np.ndarray:
    """Solve every frame independently with one mapped CasADi call.

    Returns x (K, nz) and per-frame success flags, or None when the batched call cannot
    report them (the normal case)."""
    K, rows, nz = data.K, data.rows, data.nz
    has_h = data.h is not None
    with quiet_stdout():
        F = _conic_mapped(plugin, nz, rows, has_h, tol, K)
    args = {
        "g": data.g.T,
        "a": np.ascontiguousarray(data.A.transpose(1, 0, 2)).reshape(rows, K * nz),
        "lba": data.lba.T, "uba": data.uba.T, "lbx": data.lbx.T, "ubx": data.ubx.T,
    }
    if has_h:
        args["h"] = ca.DM(_hdiag_sparsity(nz, K), ca.DM(data.h.ravel()))
    try:
        with quiet_stdout():
            res = F(**args)
    except RuntimeError:
        # a frame made the batched evaluation fail (some plugins return an error status even
        # with error_on_fail=False): solve frame by frame and keep the flags
        if plugin == "qpoases":
            discard(plugin)
        X = np.full((K, nz), np.nan)
        ok = np.zeros(K, bool)
        for k in range(K):
            for _attempt in range(2):
                try:
                    X[k], ok[k], _ = conic_one(plugin, data, k, tol)
                except RuntimeError:
                    ok[k] = False
                if ok[k] or plugin != "qpoases":
                    break
                discard(plugin)  # a failed qpOASES instance fails every later hot start
        return X, ok
    return np.asarray(res["x"]).T.reshape(K, nz), None


def discard(plugin: str) -> None:
    """Forget cached per-frame solvers. qpOASES hot-starts every call from the previous one
    and, once a QP has failed, keeps failing: its instances are rebuilt after a failure."""
    _conic_single.cache_clear()
    _conic_mapped.cache_clear()
    if plugin == "sqpmethod":  # its qpOASES subproblem solver behaves the same way
        _nlp_single.cache_clear()


def conic_one(plugin: str, data: ConicData, k: int, tol: float, fresh: bool = False):
    """Solve frame k alone; returns (x (nz,), success, iterations). ``fresh`` builds a new
    solver instance (no hot-start state)."""
    has_h = data.h is not None
    F = (_conic_single.__wrapped__ if fresh else _conic_single)(
        plugin, data.nz, data.rows, has_h, tol)
    args = {"g": data.g[k], "a": data.A[k], "lba": data.lba[k], "uba": data.uba[k],
            "lbx": data.lbx[k], "ubx": data.ubx[k]}
    if has_h:
        args["h"] = ca.DM(ca.Sparsity.diag(data.nz), ca.DM(data.h[k]))
    with quiet_stdout():
        res = F(**args)
    st = F.stats()
    it = st.get("iter_count", -1)
    if plugin == "highs":
        it = st.get("simplex_iteration_count", it)
    return np.asarray(res["x"]).ravel(), bool(st.get("success", False)), int(it)


@lru_cache(maxsize=16)
def _conic_trajectory(plugin: str, K: int, rows: int, nz: int, has_h: bool, tol: float):
    hs = ca.Sparsity.diag(K * nz) if has_h else ca.Sparsity(K * nz, K * nz)
    As = _blockdiag_sparsity(K, rows, nz)
    opts = dict(conic_options(plugin, tol), error_on_fail=False)
    with quiet_stdout():
        return ca.conic("trajectory_" + plugin, plugin, {"h": hs, "a": As}, opts)


def conic_trajectory(plugin: str, data: ConicData, tol: float):
    """One block-diagonal problem over all frames; returns (x (K, nz), success, iterations)."""
    K, rows, nz = data.K, data.rows, data.nz
    has_h = data.h is not None
    F = _conic_trajectory(plugin, K, rows, nz, has_h, tol)
    args = {
        "g": data.g.ravel(),
        "a": ca.DM(F.sparsity_in("a"), ca.DM(_blockdiag_values(data.A))),
        "lba": data.lba.ravel(), "uba": data.uba.ravel(),
        "lbx": data.lbx.ravel(), "ubx": data.ubx.ravel(),
    }
    if has_h:
        args["h"] = ca.DM(F.sparsity_in("h"), ca.DM(data.h.ravel()))
    with quiet_stdout():
        res = F(**args)
    st = F.stats()
    it = st.get("iter_count", -1)
    if plugin == "highs":
        it = st.get("simplex_iteration_count", it)
    return np.asarray(res["x"]).ravel().reshape(K, nz), bool(st.get("success", False)), int(it)


def _kkt_fixed(data: ConicData, act_lo: np.ndarray, act_hi: np.ndarray):
    """Solve, for every frame, the equality-constrained KKT system with the variables in
    ``act_lo`` / ``act_hi`` fixed at their bounds:  [H_F Aᵀ; A 0] [z; ν] = [−g_F; rhs] (rows of
    fixed variables replaced by z_j = bound) — one batched dense solve (a frame whose system
    is singular gets NaN). Returns z (K, nz) and grad = Hz + g + Aᵀν (= μ_lo − μ_hi)."""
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
        # some frame singular (e.g. fewer free variables than rows: ν not unique): minimum-norm
        # solutions, kept only where the system is consistent (then z is still determined)
        sol = (np.linalg.pinv(M, rcond=1e-13) @ rhs[..., None])[..., 0]
        scale = np.abs(M).max(axis=(1, 2)) * np.abs(sol).max(axis=1) + np.abs(rhs).max(axis=1)
        with np.errstate(invalid="ignore"):
            bad = ~(np.abs(np.einsum("kij,kj->ki", M, sol) - rhs).max(axis=1)
                    <= 1e-12 * np.maximum(scale, 1.0))
        sol[bad] = np.nan
    z, nu = sol[:, :nz], sol[:, nz:]
    grad = data.h * z + data.g + np.einsum("kin,ki->kn", data.A, nu)
    return z, grad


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


# ----------------------------------------------------------------------- NLP solvers
@dataclass(eq=False)
class NlpData:
    """``min Σ lin z + Σ quad z² + Σ_{j<mp} pw_j z_j^p  s.t. lba ≤ A z ≤ uba, bounds``."""

    lin: np.ndarray  # (K, nz)
    quad: np.ndarray  # (K, nz)
    pw: np.ndarray  # (K, mp)
    p: float
    A: np.ndarray
    lba: np.ndarray
    uba: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray

    @property
    def K(self) -> int:
        return self.A.shape[0]

    def params(self) -> np.ndarray:
        """(K, n_par) parameter vectors: [vec(A) column-major, lin, quad, pw]."""
        K = self.K
        Av = np.ascontiguousarray(self.A.transpose(0, 2, 1)).reshape(K, -1)
        return np.concatenate([Av, self.lin, self.quad, self.pw], axis=1)

    def subset(self, idx) -> NlpData:
        return NlpData(self.lin[idx], self.quad[idx], self.pw[idx], self.p, self.A[idx],
                       self.lba[idx], self.uba[idx], self.lbx[idx], self.ubx[idx])


def nlp_data(std: StandardForm) -> tuple[NlpData, bool]:
    """The NLP form of any standard problem; the bool says whether x needs ``lp_unpack``."""
    if std.cost.is_linear:
        d = lp_data(std)
        z0 = np.zeros_like(d.g)
        return NlpData(d.g, z0, np.zeros((d.K, 0)), 1.0, d.A, d.lba, d.uba, d.lbx, d.ubx), True
    K, m, L = std.K, std.m, std.L
    quad = np.concatenate([np.zeros((K, m + L)), std.wres], axis=1)
    return (NlpData(np.zeros((K, std.nz)), quad, std.coef, std.p, std.A, std.rhs, std.rhs,
                    std.lo, std.hi), False)


def _nlp_expressions(z, Ap, lin, quad, pw, mp: int, p: float, nz: int, rows: int):
    A = ca.reshape(Ap, rows, nz)
    f = ca.dot(lin, z) + ca.dot(quad, z**2)
    if mp:
        u = z[:mp]
        f = f + ca.dot(pw, u**2 if p == 2.0 else u**p)
    return f, ca.mtimes(A, z)


@lru_cache(maxsize=32)
def _nlp_single(plugin: str, nz: int, rows: int, mp: int, p: float, tol: float, warm: bool):
    z = ca.SX.sym("z", nz)
    Ap = ca.SX.sym("A", rows * nz)
    lin, quad, pw = ca.SX.sym("lin", nz), ca.SX.sym("quad", nz), ca.SX.sym("pw", mp)
    f, g = _nlp_expressions(z, Ap, lin, quad, pw, mp, p, nz, rows)
    nlp = {"x": z, "p": ca.vertcat(Ap, lin, quad, pw), "f": f, "g": g}
    if plugin == "ipopt":
        return ca.nlpsol("frame_ipopt", "ipopt", nlp, ipopt_options(tol, warm))
    if plugin == "ipopt-monotone":
        return ca.nlpsol("frame_ipopt_m", "ipopt", nlp, ipopt_options(tol, False, "monotone"))
    if plugin == "sqpmethod":
        with quiet_stdout():
            return ca.nlpsol("frame_sqp", "sqpmethod", nlp, sqp_options(tol))
    raise ValueError(f"unknown NLP plugin {plugin!r}")


def _interior_start(lbx: np.ndarray, ubx: np.ndarray) -> np.ndarray:
    lo = np.where(np.isfinite(lbx), lbx, np.nan)
    hi = np.where(np.isfinite(ubx), ubx, np.nan)
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), np.nan)
    mid = np.where(np.isnan(mid) & np.isfinite(lo), lo + 0.5, mid)
    mid = np.where(np.isnan(mid) & np.isfinite(hi), hi - 0.5, mid)
    return np.where(np.isnan(mid), 0.0, mid)


def nlp_frames(plugin: str, data: NlpData, tol: float, warm_start: bool,
               progress=None, frames=None):
    """Solve frames one by one (Python loop, one solver built once), each started from the
    previous frame's solution when ``warm_start``. Returns x (K, nz), success (K,), iters (K,)."""
    K, rows, nz = data.K, data.A.shape[1], data.A.shape[2]
    mp = data.pw.shape[1]
    S = _nlp_single(plugin, nz, rows, mp, data.p, tol, False)
    P = data.params()
    X = np.full((K, nz), np.nan)
    ok = np.zeros(K, bool)
    its = np.full(K, -1, int)
    x_prev = None
    order = range(K) if frames is None else frames
    for count, k in enumerate(order):
        x0 = _interior_start(data.lbx[k], data.ubx[k])
        if warm_start and x_prev is not None:
            x0 = np.clip(x_prev, data.lbx[k], data.ubx[k])
        with quiet_stdout() if plugin == "sqpmethod" else contextlib.nullcontext():
            r = S(x0=x0, p=P[k], lbx=data.lbx[k], ubx=data.ubx[k], lbg=data.lba[k],
                  ubg=data.uba[k])
        st = S.stats()
        X[k] = np.asarray(r["x"]).ravel()
        ok[k] = bool(st.get("success", False))
        its[k] = int(st.get("iter_count", -1))
        if ok[k] and np.all(np.isfinite(X[k])):
            x_prev = X[k]
        if progress is not None:
            progress(count + 1, K)
    return X, ok, its


@lru_cache(maxsize=8)
def _nlp_trajectory(K: int, nz: int, rows: int, mp: int, p: float, tol: float):
    Z = ca.SX.sym("Z", nz, K)
    AP = ca.SX.sym("A", rows * nz, K)
    LIN, QUAD, PW = ca.SX.sym("lin", nz, K), ca.SX.sym("quad", nz, K), ca.SX.sym("pw", mp, K)
    f = ca.sum2(ca.sum1(LIN * Z)) + ca.sum2(ca.sum1(QUAD * Z**2))
    if mp:
        U = Z[:mp, :]
        f = f + ca.sum2(ca.sum1(PW * (U**2 if p == 2.0 else U**p)))
    g_rows = []
    for i in range(rows):
        gi = 0
        for col in range(nz):
            gi = gi + AP[col * rows + i, :] * Z[col, :]
        g_rows.append(gi)
    G = ca.vertcat(*g_rows)  # rows × K
    nlp = {"x": ca.vec(Z), "p": ca.vertcat(ca.vec(AP), ca.vec(LIN), ca.vec(QUAD), ca.vec(PW)),
           "f": f, "g": ca.vec(G)}
    return ca.nlpsol("trajectory_ipopt", "ipopt", nlp, ipopt_options(tol))


def nlp_trajectory(data: NlpData, tol: float):
    """One IPOPT solve over all frames; returns x (K, nz), success, iterations."""
    K, rows, nz = data.K, data.A.shape[1], data.A.shape[2]
    mp = data.pw.shape[1]
    S = _nlp_trajectory(K, nz, rows, mp, data.p, tol)
    Av = np.ascontiguousarray(data.A.transpose(0, 2, 1)).ravel()
    par = np.concatenate([Av, data.lin.ravel(), data.quad.ravel(), data.pw.ravel()])
    x0 = _interior_start(data.lbx, data.ubx).ravel()
    r = S(x0=x0, p=par, lbx=data.lbx.ravel(), ubx=data.ubx.ravel(), lbg=data.lba.ravel(),
          ubg=data.uba.ravel())
    st = S.stats()
    return (np.asarray(r["x"]).ravel().reshape(K, nz), bool(st.get("success", False)),
            int(st.get("iter_count", -1)))


def clear_caches() -> None:
    """Drop every cached CasADi solver."""
    for f in (_conic_single, _conic_mapped, _hdiag_sparsity, _conic_trajectory, _nlp_single,
              _nlp_trajectory):
        f.cache_clear()
