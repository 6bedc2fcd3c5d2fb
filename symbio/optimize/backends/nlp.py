"""NLP (other p) through ``casadi.nlpsol``.

IPOPT (exact Hessian, bound_relax_factor = 0); per frame in a Python loop warm-started from
the previous frame; trajectory: one sparse NLP. CasADi's ``sqpmethod`` with qpOASES
subproblems is the per-frame alternative. Both are silenced by options; sqpmethod's qpOASES
prints its banner when the solver is created, so that construction is quiet (``building``).

Where the NLP comes from. The LP and QP classes (:mod:`.conic`, :mod:`.active_set`) need
matrices, H, g, A per frame, and take the kernels' numbers (the standard form's A, rhs);
an NLP needs functions, and takes the *emitted CasADi functions* of the formulation when
the problem has a symbolic source (:class:`~symbio.optimize.problem.SymbolicSource`, e.g.
every problem :func:`symbio.solve.build_problem` makes from a kernel package): the
per-frame NLP is then

    min_z  Σ_j c_j u_j^p + Σ_i wr_i r̃_i²
    s.t.   (B(θ)(s∘u) + M(θ)(λ̃/γ) − rhs(θ)) / ρ + r̃ = 0,   lo ≤ u ≤ hi

over z = [u; λ̃; r̃] of the scaled standard form (:mod:`.._standard`), with B, rhs and
M = −Cᵀ (the constrained sets) from the source's equations — the coordinate set's
``<set>_static_terms`` CasADi Function, matrix-R's projection B̄ = RᵀB̂ included — at the
frame's kernel arguments θ = (q, q̇, q̈, s, params), and the power cost's weights from
``<set>_muscle_velocities``: c_j = max(coef_scale_j (|v_j(θ)| + ε v̄)^p, tie). θ, the scalings
s, ρ, γ and the cost coefficients are the NLP's parameters, so one solver serves every
frame (and every call with the same kernel package). The frame's equations are two
CasADi functions of its parameter vector (:func:`_terms_functions`: the scaled A, b, and
the cost coefficients) — inlined in the per-frame SX NLP, mapped over the frames
(``casadi.Function.map``) in the trajectory NLP, which assembles the block-diagonal
problem from them as the numeric one does. They depend on the parameters only, so CasADi
differentiates the assembly alone (a mapped function of z *and* the parameters has its
derivatives taken in both: 3–10× slower). It is the same scaled problem as the numeric
one (A = [Bs/ρ, M/(ργ), I] at the same θ), hence the same solution; every frame is
verified on the kernels' numbers afterwards (:meth:`StaticOptimization._verify`). The
price: the NLP evaluates the equations at every function call (per frame ~10² – 10³
operations; the trajectory NLP of 360 frames is ~1.2–2.7× slower than the numeric one,
the per-frame loop unchanged, its time being IPOPT's own). Why:
the CasADi functions exist for the NLPs (../shared/DESIGN.md) — one derivation printed
for every consumer, the NLP evaluating the model's equations itself rather than a copy
of their numbers. A problem without a source (built from arrays: tests, benchmarks,
the synthetic arm of the tests) gets the numeric NLP, the same problem with A and rhs
as parameters. ``NlpData.symbolic`` says which was built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symbio.optimize._standard import StandardForm
from symbio.optimize.backends._casadi import building, lazy_casadi, per_thread_cache
from symbio.optimize.backends.conic import lp_data
from symbio.optimize.problem import SymbolicEquations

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

    #: built from the numbers (A, rhs as parameters), not from a symbolic source
    symbolic = False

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

    def solver(self, plugin: str, tol: float):
        """The per-frame solver (parameters: one row of :meth:`params`)."""
        rows, nz = self.A.shape[1:]
        return _nlp_single(plugin, nz, rows, self.pw.shape[1], self.p, tol, False)

    def trajectory(self, tol: float):
        """(solver, parameter vector) of the one NLP over all frames."""
        K, rows, nz = self.K, self.A.shape[1], self.A.shape[2]
        S = _nlp_trajectory(K, nz, rows, self.pw.shape[1], self.p, tol)
        Av = np.ascontiguousarray(self.A.transpose(0, 2, 1)).ravel()
        par = np.concatenate([Av, self.lin.ravel(), self.quad.ravel(), self.pw.ravel()])
        return S, par


@dataclass(frozen=True)
class _Structure:
    """What a symbolic NLP's solvers depend on (their cache key): the equations (by key),
    the sizes and the cost's form."""

    equations: SymbolicEquations
    m: int
    L: int
    nres: int
    rows: int
    p: float
    power: bool
    speed_offset: float = 0.0  # the power cost's ε v̄ (Cost.regularization)

    @property
    def nz(self) -> int:
        return self.m + self.L + self.nres

    @property
    def n_par(self) -> int:
        return self.equations.n_theta + 2 * self.m + self.rows + self.L + 1 + self.nres


@dataclass(eq=False)
class SymbolicNlpData:
    """The NLP of a standard problem with a symbolic source (see the module docstring):
    per frame the parameters [θ; s; ρ; γ; c; tie; wr] (c: the cost coefficients, or for
    the power cost ``coef_scale``), bounds on z, g = 0."""

    structure: _Structure
    theta: np.ndarray  # (K, n_θ)
    s: np.ndarray  # (K, m)
    rho: np.ndarray  # (K, rows)
    gam: np.ndarray  # (K, L)
    coef: np.ndarray  # (K, m)
    tie: np.ndarray  # (K,)
    wres: np.ndarray  # (K, nres)
    lbx: np.ndarray
    ubx: np.ndarray

    symbolic = True

    @property
    def K(self) -> int:
        return self.theta.shape[0]

    @property
    def lba(self) -> np.ndarray:
        return np.zeros((self.K, self.structure.rows))

    uba = lba

    def params(self) -> np.ndarray:
        return np.concatenate([self.theta, self.s, self.rho, self.gam, self.coef,
                               self.tie[:, None], self.wres], axis=1)

    def subset(self, idx) -> SymbolicNlpData:
        return SymbolicNlpData(self.structure, self.theta[idx], self.s[idx], self.rho[idx],
                               self.gam[idx], self.coef[idx], self.tie[idx], self.wres[idx],
                               self.lbx[idx], self.ubx[idx])

    def solver(self, plugin: str, tol: float):
        return _symbolic_single(plugin, self.structure, tol)

    def trajectory(self, tol: float):
        S = _symbolic_trajectory(self.structure, self.K, tol)
        return S, self.params().ravel()  # frame by frame: vec of (n_par, K)


def nlp_data(std: StandardForm, symbolic: bool = True) -> tuple[NlpData | SymbolicNlpData, bool]:
    """The NLP form of any standard problem; the bool says whether x needs ``lp_unpack``.
    Built from the problem's symbolic source when it has one (and ``symbolic``), except
    for the LP costs (their NLP is the LP with its auxiliary variables, from the numbers)."""
    if std.cost.is_linear:
        d = lp_data(std)
        z0 = np.zeros_like(d.g)
        return NlpData(d.g, z0, np.zeros((d.K, 0)), 1.0, d.A, d.lba, d.uba, d.lbx, d.ubx), True
    if symbolic and std.source is not None:
        return symbolic_nlp_data(std), False
    K, m, L = std.K, std.m, std.L
    quad = np.concatenate([np.zeros((K, m + L)), std.wres], axis=1)
    return (NlpData(np.zeros((K, std.nz)), quad, std.coef, std.p, std.A, std.rhs, std.rhs,
                    std.lo, std.hi), False)


def symbolic_nlp_data(std: StandardForm) -> SymbolicNlpData:
    """The NLP of ``std`` from its symbolic source (a non-LP cost)."""
    eqs = std.source.equations
    power = std.coef_scale is not None and eqs.velocities is not None
    st = _Structure(eqs, std.m, std.L, std.nres, std.nr, std.p, power, std.speed_offset)
    return SymbolicNlpData(
        st, std.source.theta(), np.broadcast_to(std.s, (std.K, std.m)), std.rho, std.gam,
        std.coef_scale if power else std.coef, std.tie, std.wres, std.lo, std.hi,
    )


def _parameters(st: _Structure, par):
    """The parts [θ; s; ρ; γ; c; tie; wr] of one frame's parameter vector."""
    sizes = [st.equations.n_theta, st.m, st.rows, st.L, st.m, 1, st.nres]
    cuts = np.cumsum([0] + sizes).tolist()
    return [par[a:b] for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


@per_thread_cache(maxsize=32)
def _terms_functions(st: _Structure):
    """Two casadi.Functions of one frame's parameter vector, from the symbolic equations
    at the frame's θ (the emitted kernels, inlined): ``constraint(par) → (vec A, b)``, the
    scaled constraint matrix A = [B s/ρ, M/(ργ), I] (column-major) and right-hand side
    b = rhs/ρ, and ``cost(par) → coef``, the cost coefficients (the power cost's from the
    shortening velocities). Two, so that the objective's derivatives do not evaluate the
    equations of motion."""
    with building():  # the emitted functions' graphs are shared between threads
        return _build_terms_functions(st)


def _build_terms_functions(st: _Structure):
    m, L, nres, rows = st.m, st.L, st.nres, st.rows
    par = ca.SX.sym("par", st.n_par)
    theta, s, rho, gam, c, tie, _wres = _parameters(st, par)
    B, rhs, M = st.equations.terms(theta)
    if B.shape != (rows, m) or rhs.shape != (rows, 1):
        raise ValueError(f"{st.equations.label or st.equations.key}: the symbolic equations "
                         f"give B {B.shape} and rhs {rhs.shape}, the problem ({rows}, {m}) "
                         f"and ({rows}, 1)")
    inv_rho = ca.diag(1.0 / rho)
    blocks = [ca.mtimes(inv_rho, ca.mtimes(B, ca.diag(s)))]
    if L:
        if M.shape != (rows, L):
            raise ValueError(f"the symbolic multiplier matrix is {M.shape}, not ({rows}, {L})")
        blocks.append(ca.mtimes(inv_rho, ca.mtimes(M, ca.diag(1.0 / gam))))
    if nres:
        blocks.append(ca.SX.eye(rows))
    A = ca.horzcat(*blocks)
    b = ca.mtimes(inv_rho, rhs)
    if st.power:
        v = st.equations.shortening_velocities(theta)
        coef = ca.fmax(c * (ca.fabs(v) + st.speed_offset) ** st.p, tie)
    else:
        coef = c
    constraint = ca.Function("constraint_terms", [par], [ca.vec(A), b], ["par"], ["A", "b"])
    cost = ca.Function("cost_terms", [par], [coef], ["par"], ["coef"])
    return constraint, cost


def _power(u, p: float):
    return u**2 if p == 2.0 else u**p


@per_thread_cache(maxsize=32)
def _symbolic_single(plugin: str, st: _Structure, tol: float):
    m, L = st.m, st.L
    z = ca.SX.sym("z", st.nz)
    par = ca.SX.sym("par", st.n_par)
    constraint, cost = _terms_functions(st)
    Av, b = constraint(par)  # SX arguments: the expressions are inlined
    f = ca.dot(cost(par), _power(z[:m], st.p))
    if st.nres:
        f = f + ca.dot(_parameters(st, par)[-1], z[m + L:] ** 2)
    g = ca.mtimes(ca.reshape(Av, st.rows, st.nz), z) - b
    return _nlpsol(plugin, {"x": z, "p": par, "f": f, "g": g}, tol)


@per_thread_cache(maxsize=8)
def _symbolic_trajectory(st: _Structure, K: int, tol: float):
    """The trajectory NLP: the frame's terms functions mapped over the K frames
    (``Function.map``), assembled as the numeric trajectory NLP is. The terms depend on the
    parameters only, so CasADi differentiates the assembly alone (in z); the equations are
    evaluated once per constraint (Jacobian) evaluation."""
    m, L, rows, nz = st.m, st.L, st.rows, st.nz
    Z = ca.MX.sym("Z", nz, K)
    PAR = ca.MX.sym("par", st.n_par, K)
    constraint, cost = _terms_functions(st)
    AP, Bm = constraint.map(K)(PAR)  # (rows·nz, K), (rows, K)
    f = ca.sum2(ca.sum1(cost.map(K)(PAR) * _power(Z[:m, :], st.p)))
    if st.nres:
        WRES = PAR[st.n_par - st.nres:, :]
        f = f + ca.sum2(ca.sum1(WRES * Z[m + L:, :] ** 2))
    g_rows = []
    for i in range(rows):
        gi = -Bm[i, :]
        for col in range(nz):
            gi = gi + AP[col * rows + i, :] * Z[col, :]
        g_rows.append(gi)
    nlp = {"x": ca.vec(Z), "p": ca.vec(PAR), "f": f, "g": ca.vec(ca.vertcat(*g_rows))}
    with building():
        return ca.nlpsol("trajectory_ipopt_sym", "ipopt", nlp, ipopt_options(tol))


def _nlpsol(plugin: str, nlp: dict, tol: float, warm: bool = False):
    """The per-frame solver of ``plugin`` for the problem ``nlp``."""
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
    return _nlpsol(plugin, nlp, tol, warm)


def discard() -> None:
    """Forget this thread's cached per-frame NLP solvers (sqpmethod's qpOASES subproblem
    solver keeps failing after a failure, as qpOASES in :func:`.conic.discard`)."""
    _nlp_single.cache_clear()
    _symbolic_single.cache_clear()


def _interior_start(lbx: np.ndarray, ubx: np.ndarray) -> np.ndarray:
    lo = np.where(np.isfinite(lbx), lbx, np.nan)
    hi = np.where(np.isfinite(ubx), ubx, np.nan)
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), np.nan)
    mid = np.where(np.isnan(mid) & np.isfinite(lo), lo + 0.5, mid)
    mid = np.where(np.isnan(mid) & np.isfinite(hi), hi - 0.5, mid)
    return np.where(np.isnan(mid), 0.0, mid)


def nlp_frames(plugin: str, data: NlpData | SymbolicNlpData, tol: float, warm_start: bool,
               progress=None, frames=None):
    """Solve frames one by one (Python loop, one solver built once), each started from the
    previous frame's solution when ``warm_start``. Returns x (K, nz), success (K,), iters (K,)."""
    K, nz = data.K, data.lbx.shape[1]
    S = data.solver(plugin, tol)
    P, lba, uba = data.params(), data.lba, data.uba
    X = np.full((K, nz), np.nan)
    ok = np.zeros(K, bool)
    its = np.full(K, -1, int)
    x_prev = None
    order = range(K) if frames is None else frames
    for count, k in enumerate(order):
        x0 = _interior_start(data.lbx[k], data.ubx[k])
        if warm_start and x_prev is not None:
            x0 = np.clip(x_prev, data.lbx[k], data.ubx[k])
        r = S(x0=x0, p=P[k], lbx=data.lbx[k], ubx=data.ubx[k], lbg=lba[k], ubg=uba[k])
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


def nlp_trajectory(data: NlpData | SymbolicNlpData, tol: float):
    """One IPOPT solve over all frames; returns x (K, nz), success, iterations."""
    K, nz = data.K, data.lbx.shape[1]
    S, par = data.trajectory(tol)
    x0 = _interior_start(data.lbx, data.ubx).ravel()
    r = S(x0=x0, p=par, lbx=data.lbx.ravel(), ubx=data.ubx.ravel(), lbg=data.lba.ravel(),
          ubg=data.uba.ravel())
    st = S.stats()
    return (np.asarray(r["x"]).ravel().reshape(K, nz), bool(st.get("success", False)),
            int(st.get("iter_count", -1)))
