"""SYNTHETIC static-optimization problems (for benchmarks, examples and smoke tests).

Nothing here comes from the paper's recorded data (which is not available): a two-link arm
(shoulder, elbow; relative angles) performs a smooth flexion–extension with 2.5 kg in the hand
over 1.79 s, sampled at K frames; eight muscles with moment arms that vary smoothly with the
elbow angle act on it (two shoulder muscles, two biarticular, three elbow flexors, one elbow
extensor — loosely after the paper's m1…m8). The natural-form variant is built from the joint
one by a random, exactly equivalent construction (see :func:`natural_from_joint`).
"""

from __future__ import annotations

import numpy as np

from symbio.optimize.problem import JointProblem, NaturalProblem

__all__ = ["flexion_task", "natural_from_joint"]

# moment arms [m] at elbow angle θ_e: r0 + r1 sin(θ_e) per (dof, muscle)
_R0 = np.array([
    [0.025, -0.022, 0.020, -0.015, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.018, -0.012, 0.020, 0.016, 0.010, -0.020],
])
_R1 = np.array([
    [0.0, 0.0, 0.004, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.022, 0.0, 0.025, 0.012, 0.014, -0.004],
])
_PCSA = np.array([8.0, 6.0, 4.6, 6.0, 7.0, 3.0, 2.5, 12.0]) * 1e-4  # m²
_SIGMA_MAX = 1.0e6  # Pa
_NAMES = ("shoulder_flexor", "shoulder_extensor", "biceps", "triceps_long", "brachialis",
          "brachioradialis", "pronator", "triceps")


def flexion_task(K: int = 360, duration: float = 1.79, load: float = 2.5) -> JointProblem:
    """Joint-form problem (K frames, 2 dof, 8 muscles) of a SYNTHETIC flexion–extension."""
    t = np.linspace(0.0, duration, K)
    s = 0.5 * (1 - np.cos(2 * np.pi * t / duration))  # 0 → 1 → 0, smooth
    sd = np.pi / duration * np.sin(2 * np.pi * t / duration)
    sdd = 2 * np.pi**2 / duration**2 * np.cos(2 * np.pi * t / duration)
    q = np.stack([0.2 + 0.3 * s, 0.3 + 1.6 * s], axis=1)  # shoulder, elbow (relative) [rad]
    qd = np.stack([0.3 * sd, 1.6 * sd], axis=1)
    qdd = np.stack([0.3 * sdd, 1.6 * sdd], axis=1)
    # two-link arm: upper arm l1, m1; forearm + hand load at the hand (point mass)
    l1, lc1, m1, I1 = 0.30, 0.14, 2.0, 0.015
    l2, lc2, m2, I2 = 0.28, 0.12, 1.4, 0.010
    g = 9.81
    c2 = np.cos(q[:, 1])
    s2 = np.sin(q[:, 1])
    # forearm + load as one body: mass, CoM and inertia about the elbow
    mf = m2 + load
    cf = (m2 * lc2 + load * l2) / mf
    If = I2 + m2 * lc2**2 + load * l2**2 - mf * cf**2
    M11 = I1 + m1 * lc1**2 + If + mf * (l1**2 + cf**2 + 2 * l1 * cf * c2)
    M12 = If + mf * (cf**2 + l1 * cf * c2)
    M22 = np.full(K, If + mf * cf**2)
    h = mf * l1 * cf * s2
    cor1 = -h * (2 * qd[:, 0] * qd[:, 1] + qd[:, 1] ** 2)
    cor2 = h * qd[:, 0] ** 2
    # angles from the downward vertical: gravity torques
    a1 = q[:, 0]
    a12 = q[:, 0] + q[:, 1]
    g1 = (m1 * lc1 + mf * l1) * g * np.sin(a1) + mf * cf * g * np.sin(a12)
    g2 = mf * cf * g * np.sin(a12)
    tau = np.stack([M11 * qdd[:, 0] + M12 * qdd[:, 1] + cor1 + g1,
                    M12 * qdd[:, 0] + M22 * qdd[:, 1] + cor2 + g2], axis=1)
    R = _R0[None] + _R1[None] * np.sin(q[:, 1])[:, None, None]  # (K, 2, 8)
    B = R * _PCSA  # B̄σ = Σ_j r_j A_j σ_j
    v = np.einsum("kim,ki->km", R, qd)  # shortening velocity v = Σ r θ̇
    return JointProblem(B, tau, _PCSA, 0.0, _SIGMA_MAX, velocity=v, muscle_names=_NAMES,
                        time=t)


def natural_from_joint(pb: JointProblem, N: int = 6, seed: int = 0) -> NaturalProblem:
    """A natural-form problem with the same feasible σ and the same minimisers as ``pb``.

    Per frame: a random Ĉ (L × N, L = N − n), an orthonormal basis D of its null space, random
    X, y; B̂ = D B̄ + Ĉᵀ X and b = D τ + Ĉᵀ y. Then Dᵀ B̂ = B̄, Dᵀ b = τ, and B̂σ − Ĉᵀλ̂ = b
    holds iff B̄σ = τ and λ̂ = X σ − y.
    """
    rng = np.random.default_rng(seed)
    K, n, m = pb.B.shape
    L = N - n
    if L < 1:
        raise ValueError("N must exceed the number of joint coordinates")
    Bh = np.empty((K, N, m))
    Ch = np.empty((K, L, N))
    b = np.empty((K, N))
    C0 = rng.normal(size=(L, N))
    X = rng.normal(size=(L, m)) * np.abs(pb.B).max()
    y = rng.normal(size=L) * np.abs(pb.tau).max()
    for k in range(K):
        C = C0 + 0.1 * np.sin(k / 17.0) * np.eye(L, N)  # varies slowly over frames
        D = np.linalg.svd(C)[2][L:].T  # (N, n), orthonormal null space
        Bh[k] = D @ pb.B[k] + C.T @ X
        b[k] = D @ pb.tau[k] + C.T @ y
        Ch[k] = C
    return NaturalProblem(Bh, Ch, b, pb.pcsa, pb.sigma_min, pb.sigma_max, pb.velocity,
                          pb.muscle_names, pb.time)
