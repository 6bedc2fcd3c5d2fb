"""Static optimization in the activations (symbio.optimize.physiology, issue 15)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from symbio.optimize import Cost, JointProblem, StaticOptimization
from symbio.optimize.physiology import (
    ActivationMap,
    Activations,
    Phys2,
    Phys3,
    activation_bounds,
)
from tests.optimize._problems import SIGMA_MAX, natural_equivalent, random_joint


def _limits(m, a_min=0.0, tau_act=0.015, tau_deact=0.06, f0=None):
    return Activations(np.full(m, 1.0) if f0 is None else f0, np.full(m, a_min),
                       np.full(m, tau_act), np.full(m, tau_deact))


def test_an_ideal_generator_in_activations_is_the_stress_problem():
    """g = A σ_max, p = 0 makes a = σ/σ_max: the p = 2 forces are the ideal ones."""
    rng = np.random.default_rng(3)
    pb, _ = random_joint(rng, K=20)
    ideal = StaticOptimization(Cost("stress", 2)).solve(pb)
    amap = ActivationMap(np.broadcast_to(pb.pcsa * SIGMA_MAX, (20, pb.n_muscles)),
                         np.zeros((20, pb.n_muscles)))
    sol = Phys2().solve(StaticOptimization(Cost("stress", 2)), pb, amap,
                        _limits(pb.n_muscles), np.arange(20.0))
    assert np.all(sol.status == "optimal")
    np.testing.assert_allclose(amap.forces(sol.sigma), ideal.force, rtol=0,
                               atol=1e-9 * np.max(ideal.force))


def test_activation_problem_is_the_independent_qp():
    """Phys. 2 with frame-varying gains and passive offsets equals min Σa² s.t.
    R (g a + p) = τ, a_min ≤ a ≤ 1 solved by SciPy (SLSQP) from the forces' equations, and
    the forces balance the stress problem's equations."""
    rng = np.random.default_rng(11)
    K, m = 6, 5
    pb, _ = random_joint(rng, K=K, m=m)
    gain = rng.uniform(0.5, 1.5, (K, m)) * pb.pcsa * SIGMA_MAX
    offset = rng.uniform(0.0, 0.05, (K, m)) * pb.pcsa * SIGMA_MAX
    amap = ActivationMap(gain, offset)
    sol = Phys2().solve(StaticOptimization(Cost("stress", 2)), pb, amap,
                        _limits(m, a_min=0.01), np.arange(float(K)))
    for k in range(K):
        R = pb.B[k] / pb.pcsa  # moment arms
        unit = np.max(np.abs(pb.tau[k]))  # constraints in units of the torques
        cons = {"type": "eq", "fun": lambda a, k=k, R=R, unit=unit:
                (R @ (gain[k] * a + offset[k]) - pb.tau[k]) / unit}
        ref = minimize(lambda a: a @ a, np.full(m, 0.5), jac=lambda a: 2 * a,
                       bounds=[(0.01, 1.0)] * m, constraints=[cons], method="SLSQP",
                       options={"ftol": 1e-14, "maxiter": 500})
        if sol.status[k] == "optimal":
            assert ref.success
            np.testing.assert_allclose(sol.sigma[k], ref.x, atol=1e-6)
        else:  # SLSQP then finds no feasible point either
            assert not ref.success or np.abs(cons["fun"](ref.x)).max() > 1e-8
    ok = sol.status == "optimal"
    assert ok.sum() >= K // 2
    forces = amap.forces(sol.sigma)
    res = pb.residual(forces / pb.pcsa)[ok]
    assert np.max(np.abs(res)) < 1e-8 * np.max(np.abs(pb.tau))


def test_natural_form_gives_the_same_activations():
    rng = np.random.default_rng(5)
    pb, _ = random_joint(rng, K=10)
    nat, _, _ = natural_equivalent(rng, pb)
    gain = rng.uniform(0.5, 1.5, (10, pb.n_muscles)) * pb.pcsa * SIGMA_MAX
    amap = ActivationMap(gain, np.zeros_like(gain))
    lim = _limits(pb.n_muscles)
    a_j = Phys2().solve(StaticOptimization(Cost("stress", 2)), pb, amap, lim, np.arange(10.0))
    a_n = Phys2().solve(StaticOptimization(Cost("stress", 2)), nat, amap, lim, np.arange(10.0))
    both = (a_j.status == "optimal") & (a_n.status == "optimal")
    assert both.sum() >= 5
    np.testing.assert_allclose(a_j.sigma[both], a_n.sigma[both], atol=1e-8)


def test_activation_bounds_solve_the_activation_dynamics():
    """eq. 15 against the ODE da/dt = (u − a)/τ (τ_act when u > a, τ_deact else)
    integrated numerically with the excitation held at 1 and at 0."""
    for a0 in (0.0, 0.3, 0.9):
        lo, hi = activation_bounds(a0, 0.02, 0.015, 0.06)
        up = solve_ivp(lambda t, a: (1 - a) / 0.015, (0, 0.02), [a0], rtol=1e-11, atol=1e-13)
        down = solve_ivp(lambda t, a: (0 - a) / 0.06, (0, 0.02), [a0], rtol=1e-11, atol=1e-13)
        assert hi == pytest.approx(up.y[0, -1], abs=1e-9)
        assert lo == pytest.approx(down.y[0, -1], abs=1e-9)
    lo, hi = activation_bounds(0.5, 1e-9, 0.015, 0.06)
    assert lo == pytest.approx(0.5) and hi == pytest.approx(0.5)
    lo, hi = activation_bounds(0.5, 100.0, 0.015, 0.06, a_min=0.02)
    assert lo == pytest.approx(0.02) and hi == pytest.approx(1.0)


def test_phys3_frames_stay_within_reach_of_the_frame_before():
    K, m = 30, 4
    t = np.arange(K) * 0.01
    pcsa = np.array([3e-4, 5e-4, 4e-4, 6e-4])
    arms = np.array([[0.03, 0.02, -0.025, 0.01]])
    # a smooth flexion torque that rises fast: the activations cannot follow everywhere
    tau = (8.0 * np.sin(np.pi * t / t[-1]) ** 2 + 1.0)[:, None]
    pb = JointProblem(np.broadcast_to(arms * pcsa, (K, 1, m)), tau, pcsa, 0.0, SIGMA_MAX)
    gain = np.broadcast_to(pb.pcsa * SIGMA_MAX, (K, pb.n_muscles)).copy()
    amap = ActivationMap(gain, np.zeros_like(gain))
    lim = _limits(pb.n_muscles, tau_act=0.05, tau_deact=0.2)
    sol = Phys3().solve(StaticOptimization(Cost("stress", 2)), pb, amap, lim, t)
    free = Phys2().solve(StaticOptimization(Cost("stress", 2)), pb, amap, lim, t)
    checked = 0
    for k in range(1, K):
        if sol.status[k - 1] == "optimal" and sol.status[k] == "optimal":
            lo, hi = activation_bounds(sol.sigma[k - 1], 0.01, 0.05, 0.2)
            assert np.all(sol.sigma[k] >= lo - 1e-9) and np.all(sol.sigma[k] <= hi + 1e-9)
            checked += 1
    assert checked == K - 1
    # the dynamics bind: some frame differs from the unconstrained Phys. 2 answer
    both = (sol.status == "optimal") & (free.status == "optimal")
    assert np.max(np.abs(sol.sigma[both] - free.sigma[both])) > 1e-3


def test_a_map_rejects_a_falling_force():
    with pytest.raises(ValueError, match="gain < 0"):
        ActivationMap([[-1.0]], [[0.0]])
