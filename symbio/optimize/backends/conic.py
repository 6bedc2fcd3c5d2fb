"""LP and QP data layouts and the ``casadi.conic`` solvers.

* LP   (p = 1, min–max): ``casadi.conic`` with HiGHS (H = 0). Per frame: one mapped
  Function evaluated over all frames in a single call. Trajectory: one sparse LP.
* QP   (p = 2): per frame, DAQP (dual active set, dense, needs H ≻ 0) or qpOASES (H ⪰ 0:
  natural form), mapped over frames; trajectory: see :mod:`.active_set`, with PROXQP
  (sparse, :func:`conic_trajectory`) for frames the polish rejects.

Every plugin is silenced by its options (:func:`conic_options`) except qpOASES's banner,
printed whenever an instance is created: its constructions are quiet (``building``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.optimize._standard import StandardForm
from symbio.optimize.backends._casadi import building, lazy_casadi, per_thread_cache

ca = lazy_casadi(globals())

QP_PLUGINS = ("daqp", "qpoases", "proxqp", "osqp", "highs", "ipqp")

#: Plugins that print to C stdout when an instance is created (no option prevents it).
PRINTS_WHEN_CREATED = ("qpoases",)


# ----------------------------------------------------------------------------- helpers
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
@per_thread_cache(maxsize=64)
def _conic_single(plugin: str, nz: int, rows: int, has_h: bool, tol: float) -> ca.Function:
    hs = ca.Sparsity.diag(nz) if has_h else ca.Sparsity(nz, nz)
    opts = dict(conic_options(plugin, tol), error_on_fail=False)
    with building(quiet=plugin in PRINTS_WHEN_CREATED):
        return ca.conic("frame_" + plugin, plugin, {"h": hs, "a": ca.Sparsity.dense(rows, nz)},
                        opts)


@per_thread_cache(maxsize=64)
def _conic_mapped(plugin: str, nz: int, rows: int, has_h: bool, tol: float, K: int):
    S = _conic_single(plugin, nz, rows, has_h, tol)
    with building(quiet=plugin in PRINTS_WHEN_CREATED):
        # the mapped calls check out a memory of S of their own (Python calls of S use its
        # first one): create it now, not in the first call (qpOASES prints when it does)
        S.release(S.checkout())
        return S.map(K)


@per_thread_cache(maxsize=32)
def _hdiag_sparsity(nz: int, K: int) -> ca.Sparsity:
    return ca.repmat(ca.Sparsity.diag(nz), 1, K)


def conic_frames(plugin: str, data: ConicData,
                 tol: float) -> tuple[np.ndarray, np.ndarray | None]:
    """Solve every frame independently with one mapped CasADi call.

    Returns x (K, nz) and per-frame success flags, or None when the batched call cannot
    report them (the normal case)."""
    K, rows, nz = data.K, data.rows, data.nz
    has_h = data.h is not None
    F = _conic_mapped(plugin, nz, rows, has_h, tol, K)
    args = {
        "g": data.g.T,
        "a": np.ascontiguousarray(data.A.transpose(1, 0, 2)).reshape(rows, K * nz),
        "lba": data.lba.T, "uba": data.uba.T, "lbx": data.lbx.T, "ubx": data.ubx.T,
    }
    if has_h:
        args["h"] = ca.DM(_hdiag_sparsity(nz, K), ca.DM(data.h.ravel()))
    try:
        res = F(**args)
    except RuntimeError:
        # a frame made the batched evaluation fail (some plugins return an error status even
        # with error_on_fail=False): solve frame by frame and keep the flags
        if plugin == "qpoases":
            discard()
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
                discard()  # a failed qpOASES instance fails every later hot start
        return X, ok
    return np.asarray(res["x"]).T.reshape(K, nz), None


def discard() -> None:
    """Forget this thread's cached per-frame conic solvers. qpOASES hot-starts every call
    from the previous one and, once a QP has failed, keeps failing: its instances are
    rebuilt after a failure."""
    _conic_single.cache_clear()
    _conic_mapped.cache_clear()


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
    res = F(**args)
    st = F.stats()
    it = st.get("iter_count", -1)
    if plugin == "highs":
        it = st.get("simplex_iteration_count", it)
    return np.asarray(res["x"]).ravel(), bool(st.get("success", False)), int(it)


@per_thread_cache(maxsize=16)
def _conic_trajectory(plugin: str, K: int, rows: int, nz: int, has_h: bool, tol: float):
    hs = ca.Sparsity.diag(K * nz) if has_h else ca.Sparsity(K * nz, K * nz)
    As = _blockdiag_sparsity(K, rows, nz)
    opts = dict(conic_options(plugin, tol), error_on_fail=False)
    with building(quiet=plugin in PRINTS_WHEN_CREATED):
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
    res = F(**args)
    st = F.stats()
    it = st.get("iter_count", -1)
    if plugin == "highs":
        it = st.get("simplex_iteration_count", it)
    return np.asarray(res["x"]).ravel().reshape(K, nz), bool(st.get("success", False)), int(it)
