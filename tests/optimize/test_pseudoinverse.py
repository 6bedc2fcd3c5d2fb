"""Pseudoinverse method, eq. (25), and its bound post-processing."""

import numpy as np
import pytest

from symbio.optimize import Cost, JointProblem, PseudoInverse, StaticOptimization, pseudoinverse

from ._problems import SIGMA_MAX, random_joint


def test_raw_equation_25():
    rng = np.random.default_rng(40)
    pb, _ = random_joint(rng, K=10, n=2, m=8)
    sol = pseudoinverse(pb, bounds=False)
    for k in range(pb.n_frames):
        B = pb.B[k]
        expect = B.T @ np.linalg.solve(B @ B.T, pb.tau[k])  # σ = B̄ᵀ(B̄B̄ᵀ)⁻¹τ
        np.testing.assert_allclose(sol.sigma[k], expect, rtol=1e-9, atol=1e-9 * SIGMA_MAX)
        np.testing.assert_allclose(sol.sigma[k], np.linalg.pinv(B) @ pb.tau[k], rtol=1e-8,
                                   atol=1e-9 * SIGMA_MAX)


def mixed_problem(rng, K=60, m=8, force=False):
    """Half the frames have an interior pseudoinverse solution (τ = B̄ W⁻¹B̄ᵀ y with W⁻¹B̄ᵀy
    inside the bounds; W = I, or diag(A²) for the force cost), half a random τ."""
    pcsa = rng.uniform(2e-4, 1e-3, m)
    r = np.stack([rng.uniform(0.01, 0.04, (K, m)), rng.normal(0, 0.03, (K, m))], axis=1)
    B = r * pcsa
    tau = np.empty((K, 2))
    for k in range(K):
        if k % 2 == 0:
            while True:
                y = rng.normal(size=2)
                s0 = B[k].T @ y / (pcsa**2 if force else 1.0)
                if np.all(s0 > 0):
                    break
            s0 *= rng.uniform(0.2, 0.9) * SIGMA_MAX / s0.max()
        else:
            s0 = rng.uniform(0, SIGMA_MAX, m) * (rng.uniform(size=m) < 0.5)
        tau[k] = B[k] @ s0
    return JointProblem(B, tau, pcsa, 0.0, SIGMA_MAX)


def test_equals_qp_where_no_bound_is_active():
    rng = np.random.default_rng(41)
    pb = mixed_problem(rng)
    pi = pseudoinverse(pb)
    qp = StaticOptimization(Cost("stress", 2)).solve(pb)
    assert qp.ok
    free = ~(qp.at_lower.any(axis=1) | qp.at_upper.any(axis=1))
    assert free.sum() >= 25
    np.testing.assert_allclose(pi.sigma[free] / SIGMA_MAX, qp.sigma[free] / SIGMA_MAX, atol=1e-9)
    print(f"\npseudoinverse vs QP p=2 (flexor-dominated problem): {free.sum()}/{pb.n_frames} "
          f"frames without an active bound, all equal to 1e-9")


def test_with_active_bounds_generally_not_the_qp():
    """Random antagonistic moment arms: count on how many frames with an active bound the
    clipped pseudoinverse still equals the QP; where it does not, it costs more."""
    rng = np.random.default_rng(44)
    pb, _ = random_joint(rng, K=100, n=2, m=8, zero_frac=0.3)
    pi = pseudoinverse(pb)
    qp = StaticOptimization(Cost("stress", 2)).solve(pb)
    assert qp.ok
    free = ~(qp.at_lower.any(axis=1) | qp.at_upper.any(axis=1))
    both = pi.optimal & qp.optimal
    agree = both & np.all(np.abs(pi.sigma - qp.sigma) <= 1e-7 * SIGMA_MAX, axis=1)
    active = ~free
    print(f"\npseudoinverse vs QP p=2 (random antagonists): {int(free.sum())} frames without "
          f"active bound (agree: {int(np.sum(agree & free))}); with an active bound "
          f"{int(np.sum(agree & active))}/{int(active.sum())} agree, "
          f"{int(np.sum(both & active & ~agree))} differ, post-processing failed on "
          f"{int(np.sum(~pi.optimal))} (feasible) frames")
    assert np.all(agree[free & pi.optimal])
    assert np.all(pi.objective[both] >= qp.objective[both] * (1 - 1e-9))
    differ = both & ~agree
    assert differ.sum() > 0
    assert np.all(pi.objective[differ] > qp.objective[differ])


def test_post_processing_is_feasible_or_flagged():
    rng = np.random.default_rng(42)
    pb, _ = random_joint(rng, K=40, n=2, m=6)
    sol = pseudoinverse(pb)
    ok = sol.optimal
    assert ok.sum() > 20
    assert np.all(sol.sigma[ok] >= 0) and np.all(sol.sigma[ok] <= SIGMA_MAX)
    r = np.abs(np.einsum("knm,km->kn", pb.B[ok], sol.sigma[ok]) - pb.tau[ok]).max(axis=1)
    assert np.all(r <= 1e-8 * np.abs(pb.tau[ok]).max())
    # every frame here is feasible by construction: failures are "failed", not "infeasible"
    assert set(sol.status[~ok]) <= {"failed"}
    assert np.all(np.isnan(sol.sigma[~ok]))


def test_clipping_by_hand():
    """1 dof, c = (2, 1, −1)·1e-5: eq. 25 gives σ ∝ c, so the antagonist is negative; it is
    clipped to 0 and τ is shared by the other two in proportion to c."""
    c = np.array([2e-5, 1e-5, -1e-5])
    pb = JointProblem(B=[[c]], tau=[[6.0]], pcsa=[1e-4] * 3, sigma_min=0.0, sigma_max=1e6)
    raw = pseudoinverse(pb, bounds=False)
    np.testing.assert_allclose(raw.sigma[0], 6.0 * c / np.dot(c, c))
    sol = pseudoinverse(pb)
    cf = c[:2]
    np.testing.assert_allclose(sol.sigma[0], np.r_[6.0 * cf / np.dot(cf, cf), 0.0], rtol=1e-12)
    assert sol.iterations[0] == 1 and sol.at_lower[0].tolist() == [False, False, True]


def test_infeasible_frame():
    c = np.array([2e-5, 1e-5])
    pb = JointProblem(B=[[c], [c]], tau=[[10.0], [100.0]], pcsa=[1e-4] * 2, sigma_min=0.0,
                      sigma_max=1e6)
    sol = pseudoinverse(pb)
    assert sol.status.tolist() == ["optimal", "infeasible"]
    assert np.all(np.isnan(sol.sigma[1]))
    assert sol.residual[1] == pytest.approx(100.0 - 30.0, rel=1e-9)  # capacity Σ c σmax = 30


def test_weighted_pseudoinverse_equals_force_qp():
    rng = np.random.default_rng(43)
    pb = mixed_problem(rng, K=30, force=True)
    cost = Cost("force", 2)
    pi = PseudoInverse(cost).solve(pb)
    qp = StaticOptimization(cost).solve(pb)
    free = ~(qp.at_lower.any(axis=1) | qp.at_upper.any(axis=1))
    assert free.sum() >= 3
    np.testing.assert_allclose(pi.sigma[free] / SIGMA_MAX, qp.sigma[free] / SIGMA_MAX, atol=1e-9)


@pytest.mark.parametrize("force", [False, True])
def test_releasing_post_processing_is_the_qp_optimum(force):
    """With release=True a clipped muscle is released when its bound does not hold the
    optimum: the result equals the p = 2 QP (an independent solver) on every frame, also
    those with active bounds where the paper's one-way clipping does not."""
    rng = np.random.default_rng(45)
    pb, _ = random_joint(rng, K=120, n=2, m=8, zero_frac=0.3)
    cost = Cost("force" if force else "stress", 2)
    qp = StaticOptimization(cost).solve(pb)
    exact = PseudoInverse(cost, release=True).solve(pb)
    paper = PseudoInverse(cost).solve(pb)
    both = qp.optimal & exact.optimal
    assert both.sum() >= 100 and np.array_equal(qp.status == "infeasible",
                                               exact.status == "infeasible")
    np.testing.assert_allclose(exact.sigma[both] / SIGMA_MAX, qp.sigma[both] / SIGMA_MAX,
                               atol=1e-9)
    active = both & (qp.at_lower.any(axis=1) | qp.at_upper.any(axis=1))
    one_way = np.all(np.abs(paper.sigma - qp.sigma) <= 1e-7 * SIGMA_MAX, axis=1)
    assert active.sum() > 0 and np.sum(active & ~one_way) > 0  # the release is needed
    assert "releasing" in exact.solver and "p = 2 optimum" in exact.info["note"]


def test_release_by_hand():
    """One joint, two flexors with moment arms 1 and 2 (A = 1): min σ₁² + σ₂², σ₁ + 2σ₂ = 3
    gives σ = (0.6, 1.2). With σ_max = 1 the one-way clipping fixes σ₂ = 1 and leaves
    σ₁ = 1; with σ₁ ≥ 0.9 (a lower bound) the first pass clips σ₁ = 0.9, σ₂ = 1.05 exceeds
    σ_max, clipped — and no free muscle is left; the releasing variant frees σ₁: (1, 1)."""
    pb = JointProblem(B=[[[1.0, 2.0]]], tau=[[3.0]], pcsa=[1.0, 1.0], sigma_min=[0.9, 0.0],
                      sigma_max=[2.0, 1.0])
    exact = PseudoInverse(release=True).solve(pb)
    np.testing.assert_allclose(exact.sigma[0], [1.0, 1.0], atol=1e-12)
    qp = StaticOptimization(Cost("stress", 2)).solve(pb)
    np.testing.assert_allclose(qp.sigma[0], [1.0, 1.0], atol=1e-9)
