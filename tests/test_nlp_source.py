"""The NLPs of static optimization are built from the formulation's emitted CasADi
functions (issue 10, "one derivation, several printers, for real"): IPOPT's, asked for by
``solver="ipopt"`` (the default for the smooth costs is Newton's method on the numbers,
tests/optimize/test_newton.py, with IPOPT from the source for the frames it leaves).

``solve_motion`` attaches the kernel package's CasADi functions to its problem (a symbolic
source); IPOPT / sqpmethod, per frame and whole trajectory, then evaluate the equations of
motion themselves at each frame's θ = (q, q̇, q̈, s, params). That NLP gives the same σ as
the NLP built from the kernels' numbers (the same problem without its source) to the
solver's tolerance, in minimal (absolute angles, matrix-R) and natural coordinates, for
non-quadratic costs (stress and power, p = 3). A source that disagrees with the numbers
is caught by the verification of every frame on the numbers. The motion is the SYNTHETIC
stand-in task."""

from __future__ import annotations

import dataclasses
import threading
import types

import numpy as np
import pytest

from symbio.kernels import casadi_functions
from symbio.model import load_model
from symbio.motion import Trajectory, load_motion
from symbio.optimize import (
    Cost,
    JointProblem,
    StaticOptimization,
    SymbolicEquations,
    SymbolicSource,
    check_kkt,
)
from symbio.solve import solve_motion

pytest.importorskip("casadi")

MODEL = load_model("upper_limb")
TRAJ = load_motion(MODEL, "synthetic")
SIGMA_TOL = 1e-9  # relative to σ_max: the solver's tolerance


def _numeric(problem):
    """The same problem without its symbolic source (the NLP from the numbers)."""
    return dataclasses.replace(problem, source=None)


@pytest.mark.parametrize("coords", ["absolute_angles", "natural", "matrix_r"])
@pytest.mark.parametrize("cost", ["stress", "power"])
@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_symbolic_nlp_equals_numeric_nlp(coords, cost, form):
    res = solve_motion(MODEL, TRAJ, cost=cost, p=3, solver="ipopt", coords=coords, form=form)
    sol = res.solution
    assert sol.info["nlp_source"] == "casadi"
    assert sol.info["nlp_equations"] == f"{res.coords}_static_terms (CasADi)"
    ref = StaticOptimization(Cost(cost, 3), form=form, solver="ipopt").solve(
        _numeric(res.problem))
    assert ref.info["nlp_source"] == "numeric"
    assert (sol.status == "optimal").all() and (ref.status == "optimal").all()
    smax = res.problem.sigma_max.max()
    d = np.abs(sol.sigma - ref.sigma).max() / smax
    print(f"{coords} {cost} p=3 {form}: max |σ_casadi − σ_numeric| / σ_max = {d:.1e}")
    assert d < SIGMA_TOL
    np.testing.assert_allclose(sol.objective, ref.objective, rtol=1e-8,
                               atol=1e-8 * ref.objective.max())
    rep = check_kkt(res.problem, Cost(cost, 3), sol, tol=1e-6)
    assert rep.all_ok, rep.summary()


def test_per_frame_and_trajectory_agree_through_the_source():
    a = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt", coords="natural")
    b = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt", coords="natural",
                     form="trajectory")
    assert a.solution.info["nlp_source"] == b.solution.info["nlp_source"] == "casadi"
    assert np.abs(a.sigma - b.sigma).max() < SIGMA_TOL * a.problem.sigma_max.max()


@pytest.mark.parametrize(
    "cost,kw",
    [("power", dict(solver="sqpmethod")), ("stress", dict(reserve=1e3)),
     ("stress", dict(reserve=1e3, form="trajectory"))],
)
def test_sqpmethod_and_reserves_through_the_source(cost, kw):
    pb = solve_motion(MODEL, TRAJ, cost=cost, p=3, solver="ipopt", coords="matrix_r").problem
    kw = {"solver": "ipopt", **kw}
    sym = StaticOptimization(Cost(cost, 3), **kw).solve(pb)
    num = StaticOptimization(Cost(cost, 3), **kw).solve(_numeric(pb))
    assert sym.info["nlp_source"] == "casadi" and num.info["nlp_source"] == "numeric"
    assert sym.ok and num.ok
    assert np.abs(sym.sigma - num.sigma).max() < SIGMA_TOL * pb.sigma_max.max()
    if "reserve" in kw:
        np.testing.assert_allclose(sym.reserve, num.reserve, rtol=0, atol=1e-9)


def test_lp_and_qp_take_the_numbers():
    """LPs and QPs are solved from the numbers: their problems are built without the
    symbolic source (copying every frame's arguments for it cost 1.6 µs per frame)."""
    for p in (1, 2):
        res = solve_motion(MODEL, TRAJ, cost="stress", p=p)
        assert res.problem.source is None
        assert res.solution.info["nlp_source"] is None
        assert "ipopt" not in res.solution.solver
    assert solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt").problem.source is not None


def _wrong(source: SymbolicSource, factor: float) -> SymbolicSource:
    """The same source with its right-hand side scaled by ``factor``."""
    eq = source.equations

    def equations(*args):
        B, rhs, C = eq.equations(*args)
        return B, rhs * factor, C

    wrong = dataclasses.replace(eq, equations=equations, key=("wrong", factor, eq.key))
    return SymbolicSource(wrong, source.arguments)


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_the_nlp_evaluates_the_source_and_the_numbers_check_it(form):
    """A source whose rhs is 0.1 % off: the NLP solves *its* equations (σ scales with the
    rhs where no bound is active), and the verification on the numbers rejects every frame
    — nothing is returned as a solution."""
    res = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt", coords="absolute_angles",
                       form=form)
    pb = res.problem
    wrong = dataclasses.replace(pb, source=_wrong(pb.source, 1.001))
    sol = StaticOptimization(Cost("stress", 3), form=form, solver="ipopt").solve(wrong)
    assert sol.info["nlp_source"] == "casadi"
    assert not (sol.status == "optimal").any()
    assert np.isnan(sol.sigma).all()
    # what the solver found satisfies the wrong equations, not the numbers
    got = sol.sigma_least_violation
    r_wrong = np.einsum("kim,km->ki", pb.B, got) - 1.001 * pb.tau
    finite = np.isfinite(got).all(axis=1)
    assert finite.any()
    scale = np.abs(pb.tau).max()
    assert np.abs(r_wrong[finite]).max() < 1e-8 * scale < np.abs(sol.residual[finite]).min()


def _quick_flicks(model, frames=121):
    """Elbow flicks near full extension (as in tests/test_solve.py): origin–insertion
    triceps lack the lever for the extension torque at the turning points."""
    t = np.linspace(0.0, 1.2, frames)
    w = 2 * np.pi / 0.3
    a = np.radians(3.0)
    th_e = np.radians(5.0) - a * np.cos(w * t)
    phi = np.column_stack([0 * t, th_e])
    phid = np.column_stack([0 * t, a * w * np.sin(w * t)])
    phidd = np.column_stack([0 * t, a * w**2 * np.cos(w * t)])
    return Trajectory.from_angles(model, t, phi, phid, phidd, synthetic=True,
                                  source="test: elbow flicks near full extension")


@pytest.mark.parametrize("form", ["per_frame", "trajectory"])
def test_infeasible_frames_still_reported(form):
    oi = load_model("upper_limb_oi")
    res = solve_motion(oi, _quick_flicks(oi), cost="stress", p=3, solver="ipopt", form=form)
    assert res.solution.info["nlp_source"] == "casadi"
    ref = StaticOptimization(Cost("stress", 3), form=form, solver="ipopt").solve(
        _numeric(res.problem))
    bad = res.status == "infeasible"
    assert bad.any() and (res.status[~bad] == "optimal").all()
    np.testing.assert_array_equal(res.status, ref.status)
    assert np.isnan(res.force[bad]).all() and (res.residual[bad] > 1e-6).all()
    ok = ~bad
    assert np.abs(res.sigma[ok] - ref.sigma[ok]).max() < SIGMA_TOL * oi.muscles[0].stress_max


def test_concurrent_symbolic_solves_match_serial():
    res = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt", coords="natural")
    pb = res.problem.subset(np.arange(0, 360, 6))
    serial = StaticOptimization(Cost("stress", 3), solver="ipopt").solve(pb).sigma
    out = [None] * 3

    def run(i):
        out[i] = StaticOptimization(Cost("stress", 3), solver="ipopt").solve(pb).sigma

    threads = [threading.Thread(target=run, args=(i,)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for sig in out:
        np.testing.assert_array_equal(sig, serial)


def test_problem_checks_its_source():
    res = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt", coords="natural")
    pb = res.problem
    src = pb.source
    assert src.n_frames == 360 and src.theta().shape == (360, src.equations.n_theta)
    sub = pb.subset(np.arange(10))
    assert sub.source.n_frames == 10
    np.testing.assert_array_equal(sub.source.theta(), src.theta()[:10])
    with pytest.raises(ValueError, match="frames"):
        dataclasses.replace(pb, source=src.subset(np.arange(5)))
    joint = solve_motion(MODEL, TRAJ, cost="stress", p=2).problem
    with pytest.raises(ValueError, match="eq. \\(20\\)"):
        JointProblem(joint.B, joint.tau, joint.pcsa, joint.sigma_min, joint.sigma_max,
                     source=src)
    with pytest.raises(ValueError, match="columns"):
        SymbolicSource(src.equations, {**src.arguments, "q": src.arguments["q"][:, :2]})
    # equal keys, equal equations (the solvers are cached by them)
    again = solve_motion(MODEL, TRAJ, cost="stress", p=3, solver="ipopt",
                         coords="natural").problem.source
    assert again.equations == src.equations and hash(again.equations) == hash(src.equations)
    assert isinstance(src.equations, SymbolicEquations)


def test_no_casadi_target_no_source():
    fake = types.SimpleNamespace(MANIFEST={"targets": ["c", "python"]}, __file__=__file__,
                                 __name__="fake")
    assert casadi_functions(fake) is None
