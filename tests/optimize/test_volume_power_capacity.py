"""The volume cost (decomposition invariance), the power cost's undetermined frames and its
regularization, and the muscles' capacity — each against a hand-computed case or an
identity that must hold."""

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, StaticOptimization, capacity
from tests.optimize._problems import natural_equivalent, random_joint


def _one_joint(r, pcsa, length, tau=10.0, sigma_max=1e7):
    r = np.asarray(r, float)
    return JointProblem(
        B=[[r * np.asarray(pcsa)]], tau=[[tau]], pcsa=pcsa, sigma_min=0.0,
        sigma_max=sigma_max, reference_length=length,
    )


def test_volume_cost_closed_form():
    # min Σ V σ² s.t. Σ r A σ = τ: σ_j = λ r_j A_j / (2 V_j) = λ r_j / (2 l_j), so σ ∝ r/l
    r, A, ell = np.array([0.03, 0.02]), np.array([4e-4, 9e-4]), np.array([0.3, 0.1])
    pb = _one_joint(r, A, ell)
    sol = StaticOptimization(Cost("volume", 2)).solve(pb)
    shape = r / ell
    sigma = 10.0 / np.sum(r * A * shape) * shape
    np.testing.assert_allclose(sol.sigma[0], sigma, rtol=1e-8)


@pytest.mark.parametrize("p", [1.5, 2.0, 3.0])
def test_volume_cost_splitting_keeps_the_force(p):
    # a muscle split into k copies of PCSA A/k on the same path: under the volume cost the
    # sub-muscle forces sum to the original's; under the stress cost they do not
    r, A, ell = np.array([0.03, 0.02, -0.01]), np.array([4e-4, 9e-4, 5e-4]), np.array([.3, .1, .2])
    k = 3
    r2 = np.concatenate([r[:1].repeat(k), r[1:]])
    A2 = np.concatenate([np.full(k, A[0] / k), A[1:]])
    l2 = np.concatenate([ell[:1].repeat(k), ell[1:]])
    for kind, invariant in (("volume", True), ("stress", False)):
        s1 = StaticOptimization(Cost(kind, p)).solve(_one_joint(r, A, ell))
        s2 = StaticOptimization(Cost(kind, p)).solve(_one_joint(r2, A2, l2))
        original, subs = s1.force[0, 0], s2.force[0, :k].sum()
        if invariant:
            assert subs == pytest.approx(original, rel=1e-6)
            np.testing.assert_allclose(s2.force[0, k:], s1.force[0, 1:], rtol=1e-6,
                                       atol=1e-6 * original)
        else:
            assert subs < original * (1 - 1e-3)


def test_volume_cost_needs_lengths():
    pb = JointProblem(B=[[[1.0, 1.0]]], tau=[[1.0]], pcsa=[1.0, 1.0], sigma_min=0, sigma_max=9)
    with pytest.raises(ValueError, match="volume cost needs"):
        StaticOptimization(Cost("volume")).solve(pb)
    with pytest.raises(ValueError, match="positive"):
        _one_joint([0.1, 0.1], [1.0, 1.0], [0.2, 0.0])


def test_regularization_is_validated():
    with pytest.raises(ValueError, match="power cost only"):
        Cost("stress", regularization=1e-3)
    with pytest.raises(ValueError, match=">= 0"):
        Cost("power", regularization=-1.0)
    assert Cost("power", 2, regularization=1e-3).label() == "power p=2 eps=0.001"


def _power_problem():
    # frame 0: all muscles move; frame 1: muscles 0 and 1 (same row, same sign) do not move
    B = np.array([[[0.02, 0.01, 0.03], [0.0, 0.0, 0.01]]] * 2)
    v = np.array([[0.1, 0.2, 0.3], [0.0, 0.0, 0.3]])
    tau = np.array([[3.0, 0.5], [3.0, 0.5]])
    return JointProblem(B, tau, pcsa=[1.0, 1.0, 1.0], sigma_min=0.0, sigma_max=1e4, velocity=v)


def test_undetermined_by_hand():
    pb = _power_problem()
    und = Cost("power").undetermined(pb)
    # frame 1: row 1 fixes σ_2 = 50; row 0 leaves 0.02 σ_0 + 0.01 σ_1 = 1.5, free to trade
    np.testing.assert_array_equal(und, [[False, False, False], [True, True, False]])
    assert not Cost("power", regularization=1e-2).undetermined(pb).any()
    assert not Cost("stress").undetermined(pb).any()


def test_undetermined_free_muscle_fixed_by_the_equations():
    # a muscle that costs nothing but is the only one acting on a row is determined
    B = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    pb = JointProblem(B, [[1.0, 2.0]], pcsa=[1.0, 1.0], sigma_min=0, sigma_max=9,
                      velocity=[[1.0, 0.0]])
    assert not Cost("power").undetermined(pb).any()


def test_undetermined_in_natural_form_equals_joint_form():
    rng = np.random.default_rng(3)
    pb, _ = random_joint(rng, K=6, n=2, m=5, velocity=True)
    v = pb.velocity.copy()
    v[::2, :3] = 0.0  # three muscles at rest on every other frame
    pb = JointProblem(pb.B, pb.tau, pb.pcsa, pb.sigma_min, pb.sigma_max, velocity=v)
    nat, _, _ = natural_equivalent(rng, pb)
    nat = type(nat)(nat.B_hat, nat.C_hat, nat.b, nat.pcsa, nat.sigma_min, nat.sigma_max,
                    velocity=v)
    joint = Cost("power").undetermined(pb)
    assert joint[::2, :3].all() and not joint[1::2].any()  # 3 free muscles, 2 rows: a trade
    np.testing.assert_array_equal(Cost("power").undetermined(nat), joint)


def test_regularized_power_weights_and_limit():
    pb = _power_problem()
    eps = 1e-3
    w = Cost("power", regularization=eps).weights(pb)
    np.testing.assert_allclose(w, np.abs(pb.velocity) + eps * 0.3)
    # on the frame where the power cost is determined, a small ε changes the forces little
    a = StaticOptimization(Cost("power")).solve(pb)
    b = StaticOptimization(Cost("power", regularization=1e-6)).solve(pb)
    np.testing.assert_allclose(b.force[0], a.force[0], rtol=1e-4)
    # where it is not, the regularized optimum is the stress-like split ε v̄ weights give:
    # σ_0, σ_1 with equal weights minimise σ_0² + σ_1² on 0.02 σ_0 + 0.01 σ_1 = 1.5
    c = StaticOptimization(Cost("power", regularization=1e-3)).solve(pb)
    lam = 1.5 / (0.02**2 + 0.01**2)
    np.testing.assert_allclose(c.sigma[1, :2], [0.02 * lam, 0.01 * lam], rtol=1e-5)


def test_capacity_by_hand():
    B = np.array([[[0.02 * 5e-4, -0.03 * 9e-4, 0.01 * 2e-4]]])
    pb = JointProblem(B, [[-21.0]], pcsa=[5e-4, 9e-4, 2e-4], sigma_min=[1e4, 1e4, 1e4],
                      sigma_max=[7.5e5, 7.5e5, 7.5e5])
    cap = capacity(pb, ["E"])
    flex = 0.02 * 5e-4 * 7.5e5 - 0.03 * 9e-4 * 1e4 + 0.01 * 2e-4 * 7.5e5
    ext = 0.02 * 5e-4 * 1e4 - 0.03 * 9e-4 * 7.5e5 + 0.01 * 2e-4 * 1e4
    assert cap.flexor[0, 0] == pytest.approx(flex) and cap.extensor[0, 0] == pytest.approx(ext)
    assert cap.shortfall[0, 0] == pytest.approx(-21.0 - ext)  # ext = −20.13 N·m
    assert cap.explain(0) == ("E: needs 21 N·m extensor torque, the muscles give at most "
                              "20.1 N·m (short by 0.87 N·m)")


def test_capacity_exceeded_frames_are_infeasible():
    # the identity: a demand outside one row's range cannot be met by any σ in the bounds
    rng = np.random.default_rng(7)
    pb, _ = random_joint(rng, K=40, n=2, m=4)
    tau = pb.tau * rng.uniform(0.5, 3.0, size=(40, 1))  # push some frames out of reach
    pb = JointProblem(pb.B, tau, pb.pcsa, pb.sigma_min, pb.sigma_max)
    cap = capacity(pb)
    sol = StaticOptimization(Cost("stress", 2)).solve(pb)
    bad = sol.status == "infeasible"
    ex = cap.exceeded.any(axis=1)
    assert ex.any() and not (ex & ~bad).any()
    assert np.array_equal(cap.coupled(bad), bad & ~ex)
    # inside the range on one row, σ at that row's extreme meets exactly the capacity
    k = int(np.flatnonzero(~ex)[0])
    best = np.where(pb.B[k, 0] > 0, pb.sigma_max[k], pb.sigma_min[k])
    assert pb.B[k, 0] @ best == pytest.approx(cap.flexor[k, 0])


def test_capacity_needs_minimal_coordinates():
    rng = np.random.default_rng(1)
    pb, _ = random_joint(rng, K=2)
    nat, _, _ = natural_equivalent(rng, pb)
    with pytest.raises(TypeError, match="minimal coordinates"):
        capacity(nat)
    with pytest.raises(ValueError, match="names"):
        capacity(pb, ["only one"])
