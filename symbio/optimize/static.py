"""Static optimization driver: choose the solver by structure, solve, verify every frame.

>>> import numpy as np
>>> from symbio.optimize import JointProblem, Cost, StaticOptimization
>>> pb = JointProblem(B=[[[0.02e-4, 0.04e-4]]], tau=[[3.0]], pcsa=[1e-4, 1e-4],
...                   sigma_min=0.0, sigma_max=1e6)
>>> sol = StaticOptimization(Cost("stress", 2)).solve(pb)
>>> sol.status.tolist(), np.round(sol.sigma / 1e5, 6).tolist()
(['optimal'], [[3.0, 6.0]])
"""

from __future__ import annotations

import sys
import time as _time
from dataclasses import dataclass

import numpy as np

from symbio import progress
from symbio.optimize import backends as bk
from symbio.optimize._standard import StandardForm, standardize
from symbio.optimize.cost import Cost
from symbio.optimize.solution import Solution

__all__ = ["StaticOptimization", "ACTIVE_TOL"]

#: A muscle is reported at a bound when within ACTIVE_TOL · s_j of it (s_j = its σ_max).
ACTIVE_TOL = 1e-7

#: Frames per batched active-set solve of the per-frame QPs (about 1 kB per frame each).
ACTIVE_SET_CHUNK = 20_000

FORMS = ("per_frame", "trajectory")
SOLVERS = ("auto", "simplex", "newton") + bk.QP_PLUGINS + bk.NLP_PLUGINS


def _count(info: dict, engines: dict) -> None:
    """Add the active-set method's frames per engine to ``info["active_set_frames"]``."""
    total = info.setdefault("active_set_frames", {"c": 0, "numpy": 0})
    for name, n in engines.items():
        total[name] = total.get(name, 0) + n


@dataclass
class StaticOptimization:
    """Solve eq. (20) or (21) frame by frame for a given cost.

    Parameters
    ----------
    cost : Cost
        The criterion; ``Cost("stress", 2)`` is Crowninshield–Brand (eq. 22).
    form : "per_frame" | "trajectory"
        ``per_frame``: K independent problems (LP frames in one mapped call of a CasADi
        solver built once, QP frames by the batched active-set method, NLP frames in a loop
        warm-started from the previous frame).
        ``trajectory``: one sparse block-diagonal problem over all frames. Both have the same
        minimisers (frames are independent).
    solver : "auto" or a plugin
        ``auto``: LP → a bounded-variable simplex method per frame in C, each frame's
        optimum certified from the original data (``info["simplex_frames"]``; HiGHS for the
        frames it leaves, and for all without a C compiler); QP → a primal–dual active-set
        method, per frame in C (built on first use; ``info["active_set_frames"]`` counts its
        frames) and over all frames
        at once in NumPy for the frames C leaves (batched KKT solves; exact certificate per
        frame; reported as "active-set"), then for the frames neither certifies: per frame
        DAQP (joint form: H ≻ 0) or qpOASES (natural form: H ⪰ 0); trajectory CasADi
        ``ipqp`` + exact active-set polish, PROXQP for frames the polish cannot certify;
        other p → "newton": Newton steps, each an exact QP by the same active-set method
        (:mod:`~symbio.optimize.backends.newton`; a frame is accepted when its KKT
        residual is below ``tol``), IPOPT per frame for the frames it leaves. Explicit
        choices: "simplex" (LP), "highs" (LP, QP), "daqp", "qpoases", "osqp", "proxqp", "ipqp" (QP),
        "newton", "ipopt" (any cost), "sqpmethod" (CasADi SQP with qpOASES subproblems;
        non-LP costs, per frame only).
        The NLPs (IPOPT, sqpmethod) are built from the problem's symbolic source — the
        formulation's emitted CasADi functions — when it has one, else from the numbers;
        ``Solution.info["nlp_source"]`` says which ("casadi" / "numeric"; None when no NLP
        was solved). LP/QP solvers and Newton take the numbers. Either way every frame is
        verified on the numbers.
    tol : float
        Solver tolerance: IPOPT ``tol`` and ``constr_viol_tol`` = 0.01·tol (1e-12 by default);
        HiGHS feasibility tolerances = tol, floored at HiGHS's minimum 1e-10; PROXQP
        ``eps_abs`` = min(tol, 1e-10); DAQP primal/dual tolerances = tol; SQP tol_pr/tol_du.
    feasibility_tol : float
        A frame is accepted when ‖residual‖∞ ≤ feasibility_tol · max(‖rhs‖∞, max_i ρ_i)
        (ρ_i: the largest muscle contribution σ_max |B_ij| to row i) and every bound holds to
        feasibility_tol · s_j. Otherwise it is re-examined: a phase-1 LP computes the least
        achievable residual; above the tolerance the frame is "infeasible", else a fallback
        solver is tried and the frame is "failed" if that does not verify either.
    warm_start : bool
        Start every NLP frame from the previous frame's solution (per-frame form). The
        batched LP/QP solvers of CasADi (HiGHS, DAQP) take no initial guess; qpOASES keeps
        its working set between consecutive calls.
    reserve : None or float
        Weight w of reserve actuators, one per equation row (OpenSim's residual/reserve
        idea): the objective becomes J(σ)/J̄ + w Σ_i |R_i|^q with q = 2 (QP, NLP) or 1 (LP
        costs), R in the units of the rows (N·m / N) and J̄ the mean cost of one muscle at
        σ_max. A large w (1e2–1e6) keeps reserves near zero unless the muscles cannot cope.
    progress : bool
        Print progress to stderr.
    """

    cost: Cost = None  # type: ignore[assignment]
    form: str = "per_frame"
    solver: str = "auto"
    tol: float = 1e-10
    warm_start: bool = True
    reserve: float | None = None
    progress: bool = False
    feasibility_tol: float = 1e-8

    def __post_init__(self) -> None:
        if self.cost is None:
            self.cost = Cost()
        if not isinstance(self.cost, Cost):
            raise TypeError("cost must be a Cost")
        if self.form not in FORMS:
            raise ValueError(f"form must be one of {FORMS}, got {self.form!r}")
        if self.solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {self.solver!r}")
        if self.reserve is not None and not (np.isfinite(self.reserve) and self.reserve > 0):
            raise ValueError("reserve must be None or a positive weight")
        if not (self.tol > 0 and self.feasibility_tol > 0):
            raise ValueError("tolerances must be positive")
        cls, s = self._problem_class(), self.solver
        if s != "auto":
            if cls == "lp" and s not in ("simplex", "highs", "ipopt"):
                raise ValueError(f"{self.cost.label()} is an LP: use solver 'simplex', "
                                 "'highs' or 'ipopt'")
            if s == "simplex" and cls != "lp":
                raise ValueError(f"'simplex' is for the LP costs (p = 1, min-max); "
                                 f"{self.cost.label()} is not one")
            if s == "newton" and cls != "nlp":
                raise ValueError(f"'newton' is for the smooth costs other than p = 2; "
                                 f"{self.cost.label()} is a QP")
            if cls == "nlp" and s not in ("newton",) + bk.NLP_PLUGINS:
                raise ValueError(f"{self.cost.label()} is an NLP: use 'newton', 'ipopt' or "
                                 "'sqpmethod'")
            if s == "sqpmethod" and self.form == "trajectory":
                raise ValueError("sqpmethod is available for form='per_frame' only")
            if s == "ipqp" and self.form != "trajectory":
                raise ValueError("ipqp (+ polish) is used for form='trajectory' only")

    # ------------------------------------------------------------------ solver choice
    def _problem_class(self) -> str:
        if self.cost.is_linear:
            return "lp"
        return "qp" if self.cost.is_quadratic else "nlp"

    def choose_solver(self, std: StandardForm) -> str:
        cls = self._problem_class()
        s = self.solver
        if s == "auto":
            if cls == "lp":
                # the C simplex, each frame certified (HiGHS takes the frames it leaves);
                # HiGHS for all when the C library cannot be built
                return "simplex" if bk.c_simplex_unavailable() is None else "highs"
            if cls == "qp":
                # per frame too: the frames' QPs are independent, and the active-set method
                # solves and certifies each one (batched, in NumPy: no solver plugin to load);
                # per frame, DAQP or qpOASES take the frames it leaves (_per_frame_fallback)
                return "active-set"
            # the smooth costs: Newton steps, each an exact QP by the active-set method
            # (IPOPT takes the frames it leaves)
            return "newton"
        # (the solver and cost were checked together when this object was made)
        if s == "daqp" and not (std.L == 0 and np.all(std.coef > 0)):
            raise ValueError("daqp needs a positive definite Hessian (joint form)")
        return s

    # ------------------------------------------------------------------------ solve
    def solve(self, problem) -> Solution:
        t0 = _time.perf_counter()
        std = standardize(problem, self.cost, self.reserve)
        plugin = self.choose_solver(std)
        K = std.K
        info: dict = {"form": self.form, "cost": self.cost.label(), "tol": self.tol,
                      "feasibility_tol": self.feasibility_tol, "objective_scale": std.cbar,
                      "reserve_weight": self.reserve}
        self._say(f"static optimization: {K} frames, {self.cost.label()}, {self.form}, {plugin}")

        # where the NLP comes from: the problem's symbolic source (the emitted CasADi
        # functions) or the numbers; LP/QP solvers always take the numbers
        info["nlp_source"] = None
        if plugin in bk.NLP_PLUGINS:
            symbolic = std.source is not None and not self.cost.is_linear
            info["nlp_source"] = "casadi" if symbolic else "numeric"
            if symbolic:
                info["nlp_equations"] = std.source.equations.label
        z, solver_ok, its, traj_iter = self._primary(plugin, std, info)
        info["trajectory_iterations"] = traj_iter
        good = solver_ok & self._verify(problem, std, z)

        status = np.where(good, "optimal", "").astype(object)
        z_least = np.full((K, std.m + std.L), np.nan)
        fallback_used: dict[str, int] = {}
        flagged = np.flatnonzero(~good)
        if flagged.size:
            self._say(f"  {flagged.size} frame(s) did not verify; examining")
            if plugin in ("qpoases", "sqpmethod"):
                bk.discard(plugin)
            if std.nres == 0:
                infeasible, zl = self._least_violation(problem, std, flagged)
                inf_idx = flagged[infeasible]
                status[inf_idx] = "infeasible"
                z_least[inf_idx] = zl[infeasible]
                flagged = flagged[~infeasible]
                if self.form == "trajectory" and inf_idx.size and flagged.size:
                    # infeasible frames spoil the whole trajectory problem: solve the rest again
                    zr, okr, _, ti = self._primary(plugin, std.subset(flagged), info)
                    info["trajectory_iterations_resolve"] = ti
                    okr = okr & self._verify(problem, std, zr, flagged)
                    z[flagged[okr]] = zr[okr]
                    status[flagged[okr]] = "optimal"
                    flagged = flagged[~okr]
            for k in flagged:
                zk, name, itk = self._fallback(problem, std, plugin, int(k))
                if zk is not None:
                    z[k] = zk
                    its[k] = itk
                    status[k] = "optimal"
                    fallback_used[name] = fallback_used.get(name, 0) + 1
                else:
                    status[k] = "failed"
        info["fallback_frames"] = fallback_used
        solver_name = plugin + "".join(f" + {n} fallback on {c} frame(s)"
                                       for n, c in fallback_used.items())
        sol = self._assemble(problem, std, z, z_least, status.astype(str), its, solver_name,
                             info, t0)
        self._say("  " + sol.summary().replace("\n", "\n  "))
        return sol

    # ------------------------------------------------------------------ internals
    def _say(self, msg: str) -> None:
        if progress.shown(self.progress):  # on a terminal only, like the bar
            print(msg, file=sys.stderr, flush=True)

    def _progress_cb(self):
        """A per-frame callback (i frames done of K) driving a progress bar with an ETA,
        shown on a terminal only (:mod:`symbio.progress`)."""
        if not progress.shown(self.progress):
            return None
        state: dict = {"bar": None, "done": 0}

        def cb(i: int, K: int) -> None:
            if state["bar"] is None:
                state["bar"] = progress.bar(K, "static optimization", unit="frame")
            state["bar"].update(i - state["done"])
            state["done"] = i
            if i >= K:
                state["bar"].close()

        return cb

    def _primary(self, plugin: str, std: StandardForm, info: dict):
        """Solve ``std`` with the chosen solver. Returns z (K, nz), solver success (K,) bool,
        iterations (K,) and the trajectory solve's iteration count; the active-set method
        adds to ``info["active_set_frames"]`` how many frames C and NumPy certified."""
        K = std.K
        its = np.full(K, -1, int)
        cls = self._problem_class()
        if plugin == "newton":
            z, ok, its = bk.newton_active_set(std, self.tol)
            return z, ok, its, None
        if plugin == "simplex":
            x, status, its = bk.simplex_lp(bk.lp_data(std), self.tol)
            counts = info.setdefault("simplex_frames", {"optimal": 0, "infeasible": 0,
                                                        "left": 0})
            counts["optimal"] += int(np.sum(status == bk.SIMPLEX_OPTIMAL))
            counts["infeasible"] += int(np.sum(status == bk.SIMPLEX_INFEASIBLE))
            counts["left"] += int(np.sum((status != bk.SIMPLEX_OPTIMAL)
                                         & (status != bk.SIMPLEX_INFEASIBLE)))
            return bk.lp_unpack(std, x), status == bk.SIMPLEX_OPTIMAL, its, None
        if plugin in ("ipopt", "sqpmethod"):
            data, unpack = bk.nlp_data(std)
            if self.form == "trajectory":
                x, ok, it = bk.nlp_trajectory(data, self.tol)
                z = bk.lp_unpack(std, x) if unpack else x
                return z, np.full(K, ok), its, it
            x, ok, its = bk.nlp_frames(plugin, data, self.tol, self.warm_start,
                                       self._progress_cb())
            z = bk.lp_unpack(std, x) if unpack else x
            return z, ok, its, None
        data = bk.lp_data(std) if cls == "lp" else bk.qp_data(std)
        if plugin == "active-set" and self.form == "per_frame":
            return self._active_set_frames(std, data, info)
        if plugin in ("active-set", "ipqp"):
            if plugin == "active-set":
                z, ok, its_f, engines = bk.active_set(data, self.tol)
                _count(info, engines)
                it = int(its_f.max(initial=0))
                if not ok.all():  # not certified by the active-set method: ipqp + polish
                    bad = np.flatnonzero(~ok)
                    zb, okb, _ = bk.ipqp_polished_trajectory(data.subset(bad), self.tol)
                    z[bad] = zb
                    ok[bad] = okb
            else:
                z, ok, it = bk.ipqp_polished_trajectory(data, self.tol)
            if not ok.all():  # polish rejected some frames (or ipqp failed): PROXQP on those
                bad = np.flatnonzero(~ok)
                zb, okb, _ = bk.conic_trajectory("proxqp", data.subset(bad), self.tol)
                z[bad] = zb
                ok[bad] = okb
            return z, ok, its, it
        if self.form == "trajectory":
            x, ok, it = bk.conic_trajectory(plugin, data, self.tol)
            z = bk.lp_unpack(std, x) if cls == "lp" else x
            return z, np.full(K, ok), its, it
        x, ok = bk.conic_frames(plugin, data, self.tol)
        z = bk.lp_unpack(std, x) if cls == "lp" else x
        return z, (np.ones(K, bool) if ok is None else ok), its, None

    def _active_set_frames(self, std: StandardForm, data, info: dict):
        """Per-frame QPs by the active-set method (C, then NumPy on the frames C leaves: in
        chunks of :data:`ACTIVE_SET_CHUNK` frames, bounding the memory of NumPy's batched KKT
        systems); the frames neither certifies by the per-frame conic solver of the structure
        (DAQP for a positive definite Hessian, the joint form; else qpOASES)."""
        K = std.K
        z = np.empty((K, data.nz))
        ok = np.empty(K, bool)
        its = np.empty(K, int)
        for start in range(0, K, ACTIVE_SET_CHUNK):
            idx = np.arange(start, min(K, start + ACTIVE_SET_CHUNK))
            sub = data if idx.size == K else data.subset(idx)
            z[idx], ok[idx], its[idx], engines = bk.active_set(sub, self.tol)
            _count(info, engines)
        if not ok.all():
            bad = np.flatnonzero(~ok)
            pd = std.L == 0 and bool(np.all(std.coef > 0))
            xb, okb = bk.conic_frames("daqp" if pd else "qpoases", data.subset(bad), self.tol)
            z[bad] = xb
            ok[bad] = True if okb is None else okb
            its[bad] = -1
        return z, ok, its, None

    def _verify(self, problem, std: StandardForm, z: np.ndarray, frames=None) -> np.ndarray:
        """Per frame: finite, bounds within tolerance, residual within tolerance (on the
        original data, after clipping σ onto its bounds)."""
        idx = np.arange(problem.n_frames) if frames is None else np.asarray(frames)
        sig, lam, res = std.subset(idx).unscale(z) if frames is not None else std.unscale(z)
        lo, hi = problem.sigma_min[idx], problem.sigma_max[idx]
        btol = self.feasibility_tol * std.s
        finite = np.all(np.isfinite(z), axis=1)
        with np.errstate(invalid="ignore"):
            in_bounds = np.all((sig >= lo - btol) & (sig <= hi + btol), axis=1)
        sig_c = np.clip(np.nan_to_num(sig), lo, hi)
        r = self._residual(problem, idx, sig_c, lam, res)
        with np.errstate(invalid="ignore"):
            ok_r = r <= self.feasibility_tol * std.frame_scale[idx]
        return finite & in_bounds & ok_r

    @staticmethod
    def _residual(problem, idx, sigma, lam, res) -> np.ndarray:
        sub = problem if len(idx) == problem.n_frames and np.all(
            idx == np.arange(problem.n_frames)) else problem.subset(idx)
        lam_ = None if lam is None else np.nan_to_num(lam)
        res_ = None if res is None else np.nan_to_num(res)
        return np.abs(sub.residual(sigma, lam_, res_)).max(axis=1)

    def _least_violation(self, problem, std: StandardForm, frames: np.ndarray):
        """Phase-1 LP on ``frames``: (infeasible mask, z_least (len, m + L))."""
        sub = std.subset(frames)
        data = bk.phase1_data(sub)
        x, _ = bk.conic_frames("highs", data, self.tol)
        zl = x[:, :std.m + std.L].copy()
        # re-solve individually where the batched call gave nothing usable
        for i in np.flatnonzero(~np.all(np.isfinite(x), axis=1)):
            xi, _, _ = bk.conic_one("highs", data, int(i), self.tol)
            zl[i] = xi[:std.m + std.L]
        sig = np.clip(zl[:, :std.m] * sub.s, problem.sigma_min[frames], problem.sigma_max[frames])
        lam = zl[:, std.m:] / sub.gam if std.L else None
        r = self._residual(problem, frames, sig, lam, None)
        zl[:, :std.m] = sig / sub.s
        infeasible = ~(r <= self.feasibility_tol * sub.frame_scale)
        return infeasible, zl

    def _fallback(self, problem, std: StandardForm, plugin: str, k: int):
        """Try other solvers on frame k; (z, name, iterations) or (None, '', -1)."""
        cls = self._problem_class()
        chain: list[str] = []
        if cls == "lp":
            chain = ["highs", "ipopt"]
        elif cls == "qp":
            chain = ["qpoases", "ipopt"]
        else:
            chain = ["ipopt-monotone", "ipopt"]
        one = std.subset(np.array([k]))
        for name in chain:
            if name in ("ipopt", "ipopt-monotone"):
                data, unpack = bk.nlp_data(one)
                x, ok, its = bk.nlp_frames(name, data, self.tol, False)
                x, ok, it = x[0], bool(ok[0]), int(its[0])
            else:
                data = bk.lp_data(one) if cls == "lp" else bk.qp_data(one)
                x, ok, it = bk.conic_one(name, data, 0, self.tol, fresh=name == "qpoases")
                unpack = cls == "lp"
            z = bk.lp_unpack(one, x[None]) if unpack else x[None]
            if ok and self._verify(problem, std, z, np.array([k]))[0]:
                return z[0], name.replace("-monotone", ""), it
        return None, "", -1

    def _assemble(self, problem, std, z, z_least, status, its, solver_name, info, t0):
        m, L = std.m, std.L
        opt = status == "optimal"
        sig, lam, res = std.unscale(np.where(opt[:, None], z, np.nan))
        # the solver's σ may lie outside a bound within the verified tolerance: say by how
        # much (Pa, per frame; 0 where it kept the bounds), then clip (NaN stays NaN)
        with np.errstate(invalid="ignore"):
            outside = np.maximum(problem.sigma_min - sig, sig - problem.sigma_max)
            info["bound_violation"] = np.where(
                opt, np.nanmax(np.maximum(outside, 0.0), axis=1, initial=0.0), np.nan
            )
        sig = np.clip(sig, problem.sigma_min, problem.sigma_max)
        # point describing each frame: solution, least-violation point, or last iterate
        sig_pt = np.where(opt[:, None], sig, np.nan)
        infeas = status == "infeasible"
        sig_pt[infeas] = z_least[infeas, :m] * std.s
        failed = status == "failed"
        if failed.any():
            s_f, _, _ = std.unscale(z)
            sig_pt[failed] = s_f[failed]
        lam_pt = None
        if L:
            lam_pt = np.where(opt[:, None], lam, np.nan)
            lam_pt[infeas] = z_least[infeas, m:] / std.gam[infeas]
            if failed.any():
                lam_pt[failed] = (z[:, m:m + L] / std.gam)[failed]
        res_pt = None if res is None else np.where(opt[:, None], res, 0.0)
        with np.errstate(invalid="ignore"):
            residual = np.abs(problem.residual(
                np.nan_to_num(sig_pt, nan=0.0),
                None if lam_pt is None else np.nan_to_num(lam_pt),
                res_pt)).max(axis=1)
            residual[~np.all(np.isfinite(sig_pt), axis=1)] = np.nan
            tol_b = ACTIVE_TOL * std.s
            at_lower = (sig_pt - problem.sigma_min) <= tol_b
            at_upper = (problem.sigma_max - sig_pt) <= tol_b
        force = problem.pcsa * sig
        objective = np.where(opt, self.cost.value(problem, np.nan_to_num(sig)), np.nan)
        reserve = share = None
        if res is not None:
            reserve = res
            with np.errstate(invalid="ignore", divide="ignore"):
                contrib = np.abs(np.einsum("kim,km->ki", problem.muscle_matrix, sig))
                denom = contrib + np.abs(res)
                share = np.where(denom > 0, np.abs(res) / denom, 0.0)
                share[~opt] = np.nan
        sig_least = np.where(opt[:, None], np.nan, sig_pt)
        return Solution(
            sigma=sig, force=force, lambda_hat=(lam if L else None), status=status,
            residual=residual, at_lower=at_lower, at_upper=at_upper, objective=objective,
            sigma_least_violation=sig_least, reserve=reserve, reserve_share=share,
            iterations=its, solver=solver_name, wall_time=_time.perf_counter() - t0,
            muscle_names=tuple(problem.muscle_names), time=problem.time, info=info,
        )
