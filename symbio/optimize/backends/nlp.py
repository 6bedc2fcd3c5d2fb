"""NLP (other p) through ``casadi.nlpsol``.

IPOPT (exact Hessian, bound_relax_factor = 0); per frame in a Python loop warm-started from
the previous frame; trajectory: one sparse NLP. CasADi's ``sqpmethod`` with qpOASES
subproblems is the per-frame alternative. Both are silenced by options; sqpmethod's qpOASES
prints its banner when the solver is created, so that construction is quiet (``building``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.optimize._standard import StandardForm
from symbio.optimize.backends._casadi import building, lazy_casadi, per_thread_cache
from symbio.optimize.backends.conic import lp_data

ca = lazy_casadi(globals())

NLP_PLUGINS = ("ipopt", "sqpmethod")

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


@per_thread_cache(maxsize=32)
def _nlp_single(plugin: str, nz: int, rows: int, mp: int, p: float, tol: float, warm: bool):
    z = ca.SX.sym("z", nz)
    Ap = ca.SX.sym("A", rows * nz)
    lin, quad, pw = ca.SX.sym("lin", nz), ca.SX.sym("quad", nz), ca.SX.sym("pw", mp)
    f, g = _nlp_expressions(z, Ap, lin, quad, pw, mp, p, nz, rows)
    nlp = {"x": z, "p": ca.vertcat(Ap, lin, quad, pw), "f": f, "g": g}
    if plugin == "ipopt":
        with building():
            return ca.nlpsol("frame_ipopt", "ipopt", nlp, ipopt_options(tol, warm))
    if plugin == "ipopt-monotone":
        with building():
            return ca.nlpsol("frame_ipopt_m", "ipopt", nlp, ipopt_options(tol, False, "monotone"))
    if plugin == "sqpmethod":
        with building(quiet=True):  # its qpOASES subproblem solver prints when created
            return ca.nlpsol("frame_sqp", "sqpmethod", nlp, sqp_options(tol))
    raise ValueError(f"unknown NLP plugin {plugin!r}")


def discard() -> None:
    """Forget this thread's cached per-frame NLP solvers (sqpmethod's qpOASES subproblem
    solver keeps failing after a failure, as qpOASES in :func:`.conic.discard`)."""
    _nlp_single.cache_clear()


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


@per_thread_cache(maxsize=8)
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
    with building():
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
