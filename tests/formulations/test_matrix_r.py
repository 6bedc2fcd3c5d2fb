"""Matrix-R (seed 001, eqs. 21–24) describes the same mechanics as the other sets.

Its projected equations Rᵀ M̂ R z̈ = Rᵀ[f̂_g + B̂ σ − M̂ Ṙż], with R and Ṙż solved per frame
from the velocity and acceleration problems, equal the joint-angle equations of the
projective scheme (M̄, d̄, f̄_g, B̄ to 1e-12 relative) on random states with a moving
support; and its static optimization and joint reactions equal those of every other
coordinate set (1e-9 × F_max) on the synthetic task — the upper limb here, a 10-segment
chain in the slow suite.
"""

from __future__ import annotations

import numpy as np
import pytest

from symbio.formulations import formulation, names
from symbio.kernels import kernel_package
from symbio.model import load_model, scale_model
from symbio.model.library import planar_chain
from symbio.motion import Trajectory, synthetic_trajectory
from symbio.solve import solve_motion
from tests.formulations._states import random_angles


def _off_distal():
    from tests.formulations.test_consistency import _off_distal as model

    return model()  # point masses, loads, a fixed support, a joint off its parent's end


MODELS = {
    "upper_limb": lambda: load_model("upper_limb"),
    "chain3_off_distal": _off_distal,
    "chain10": lambda: planar_chain(10, muscles_per_segment=3, moving_support=True, seed=10),
}
CASES = [
    pytest.param("upper_limb"),
    pytest.param("chain10", marks=pytest.mark.slow),
]


def _random_trajectory(model, K: int, seed: int) -> Trajectory:
    rng = np.random.default_rng(seed)
    phi = np.array([random_angles(model, rng) for _ in range(K)])
    n = model.dof
    t = np.linspace(0.0, 1.0, K)
    moving = model.support.motion == "prescribed"
    support = [rng.normal(0, s, (K, 2)) for s in (0.05, 1.0, 3.0)] if moving else [None] * 3
    return Trajectory.from_angles(
        model, t, phi, rng.normal(0, 2, (K, n)), rng.normal(0, 5, (K, n)), *support
    )


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.isfinite(a).all() and np.isfinite(b).all()
    scale = np.abs(b).reshape(b.shape[0], -1).max(axis=1)
    return float((np.abs(a - b).reshape(b.shape[0], -1).max(axis=1) / scale).max())


@pytest.mark.parametrize("name", [*CASES, pytest.param("chain3_off_distal")])
def test_projected_dynamics_equal_the_joint_angles(name):
    model = MODELS[name]()
    kern = kernel_package(model, ("joint_angles", "matrix_r")).load("auto")
    traj = _random_trajectory(model, 300, seed=4)
    mr = formulation("matrix_r", model)
    got = mr.projected(kern, traj)
    q, qd, qdd = traj.theta, traj.theta_d, traj.theta_dd
    s = traj.support_inputs()
    assert _rel(got.mass_matrix, kern.joint_angles_mass_matrix(q)) < 1e-12
    assert _rel(got.velocity_terms, kern.joint_angles_velocity_terms(q, qd, s)[:, :, 0]) < 1e-12
    assert _rel(got.gravity, kern.joint_angles_gravity(q)[:, :, 0]) < 1e-12
    assert _rel(got.B, kern.joint_angles_muscle_matrix(q, s)) < 1e-12
    # and so the inverse dynamics: M̄ z̈ + d̄ − f̄_g
    tau = np.einsum("kij,kj->ki", got.mass_matrix, qdd) + got.velocity_terms - got.gravity
    assert _rel(tau, kern.joint_angles_inverse_dynamics(q, qd, qdd, s)[:, :, 0]) < 1e-12
    # R maps joint-angle velocities to natural velocities: ẋ = R θ̇ + (support share)
    x, xd, _ = mr.coordinates(traj)
    still = _random_trajectory(model, 300, seed=4)
    if model.support.motion == "prescribed":
        still = Trajectory.from_angles(
            model, still.t, still.phi, still.phi_d, still.phi_dd, still.r_S,
            np.zeros_like(still.r_S), np.zeros_like(still.r_S),
        )
    _, xd_still, _ = mr.coordinates(still)
    assert _rel(np.einsum("kin,kn->ki", got.R, traj.theta_d), xd_still) < 1e-12


#: the synthetic task for static optimization: the generated chain's muscles cannot move
#: ten full segments this fast, so it is a light chain (masses × 0.02) moving over 5 s
SO_TASKS = {
    "upper_limb": lambda: (load_model("upper_limb"), 1.79),
    "chain10": lambda: (scale_model(MODELS["chain10"](), mass=0.02), 5.0),
}


@pytest.mark.parametrize("name", CASES)
def test_static_optimization_and_reactions_equal_every_set(name):
    model, duration = SO_TASKS[name]()
    traj = synthetic_trajectory(model, duration=duration)
    fmax = np.array([m.force_max for m in model.muscles])
    runs = {c: solve_motion(model, traj, cost="stress", p=2, coords=c) for c in names()}
    ref = runs["absolute_angles"]
    assert (ref.status == "optimal").all()
    for c, sol in runs.items():
        assert (sol.status == "optimal").all(), c
        assert np.max(np.abs(sol.force - ref.force) / fmax) < 1e-9, c
        for j in ref.reactions:
            d = np.max(np.abs(sol.reactions[j] - ref.reactions[j]))
            assert d < 1e-9 * fmax.max(), (c, j, d)


def test_matrix_r_multipliers_are_the_natural_ones():
    """λ̂ from Ĉᵀλ̂ = B̂σ − (M̂ẍ − f̂_g) at the optimum equals the natural set's λ̂ from its
    own optimization (the same forces, the same constraints)."""
    model = load_model("upper_limb")
    traj = synthetic_trajectory(model)
    nat = solve_motion(model, traj, coords="natural")
    kern = kernel_package(model, ("matrix_r",)).load("auto")
    lam = formulation("matrix_r", model).multipliers(kern, traj, nat.sigma)
    scale = np.abs(nat.solution.lambda_hat).max()
    assert np.max(np.abs(lam - nat.solution.lambda_hat)) < 1e-9 * scale
