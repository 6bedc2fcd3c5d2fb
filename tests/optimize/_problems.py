"""Random test problems and independent reference solutions (no symbio.optimize internals)."""

from __future__ import annotations

import itertools

import numpy as np

from symbio.optimize import JointProblem, NaturalProblem

SIGMA_MAX = 1.0e6


def random_joint(rng, K=12, n=2, m=5, zero_frac=0.4, sigma_max=SIGMA_MAX, velocity=False,
                 sigma_min=0.0):
    """B̄ = r·A with random signed moment arms (rank n a.s.), τ = B̄σ* for a random feasible σ*
    (some σ* at 0, some at σ_max, so that bounds are active in many frames)."""
    pcsa = rng.uniform(2e-4, 1e-3, size=m)
    r = rng.normal(0.0, 0.03, size=(K, n, m))
    B = r * pcsa
    u = rng.uniform(0.0, 1.0, size=(K, m))
    u[rng.uniform(size=(K, m)) < zero_frac] = 0.0
    u[rng.uniform(size=(K, m)) < 0.1] = 1.0
    sig_star = sigma_min + u * (sigma_max - sigma_min)
    tau = np.einsum("knm,km->kn", B, sig_star)
    v = rng.normal(0.0, 0.2, size=(K, m)) if velocity else None
    return JointProblem(B, tau, pcsa, sigma_min, sigma_max, velocity=v), sig_star


def natural_equivalent(rng, pb: JointProblem, N=6, orthonormal=False):
    """A natural-form problem whose feasible σ are those of ``pb``.

    Per frame: random Ĉ (L × N, L = N − n) and a basis D (N × n) of its null space — a random
    non-orthogonal one by default (D = D₀ T, T random full rank); B̂ = P B̄ + Ĉᵀ X with P chosen
    so that Dᵀ P = I (P = D (DᵀD)⁻¹), b = P τ + Ĉᵀ y. Then Dᵀ B̂ = B̄ and Dᵀ b = τ, and
    B̂σ − Ĉᵀλ̂ = b  ⇔  B̄σ = τ and λ̂ = Xσ − y.  Returns (problem, X, y).
    """
    K, n, m = pb.B.shape
    L = N - n
    Bh = np.empty((K, N, m))
    Ch = np.empty((K, L, N))
    b = np.empty((K, N))
    X = rng.normal(size=(K, L, m)) * np.abs(pb.B).max()
    y = rng.normal(size=(K, L)) * np.abs(pb.tau).max()
    for k in range(K):
        C = rng.normal(size=(L, N))
        D0 = np.linalg.svd(C)[2][L:].T
        D = D0 if orthonormal else D0 @ rng.normal(size=(n, n))
        P = D @ np.linalg.inv(D.T @ D)
        Bh[k] = P @ pb.B[k] + C.T @ X[k]
        b[k] = P @ pb.tau[k] + C.T @ y[k]
        Ch[k] = C
    nat = NaturalProblem(Bh, Ch, b, pb.pcsa, pb.sigma_min, pb.sigma_max, pb.velocity)
    return nat, X, y


def brute_force_qp(B, tau, c, lo, hi):
    """min Σ c_j σ_j² s.t. Bσ = τ, lo ≤ σ ≤ hi, by enumerating every assignment of the muscles
    to {free, lower, upper}: the optimum is the cheapest candidate that is feasible (for its
    true active set the equality-constrained minimiser over the free muscles is the optimum).
    Exact up to rounding; for m ≤ 6. Returns σ or None if no candidate is feasible."""
    n, m = B.shape
    best, best_j = None, np.inf
    scale = max(np.abs(tau).max(), (np.abs(B) * hi).max())
    for assign in itertools.product((0, 1, 2), repeat=m):
        a = np.array(assign)
        free = a == 0
        sig = np.where(a == 1, lo, np.where(a == 2, hi, 0.0))
        rhs = tau - B[:, ~free] @ sig[~free]
        if free.any():
            W = 1.0 / np.sqrt(c[free])
            y = np.linalg.lstsq(B[:, free] * W, rhs, rcond=None)[0]
            sig[free] = W * y
        if np.abs(B @ sig - tau).max() > 1e-9 * scale:
            continue
        if np.any(sig < lo - 1e-9 * hi) or np.any(sig > hi * (1 + 1e-9)):
            continue
        j = float(np.sum(c * sig**2))
        if best is None or j < best_j * (1 - 1e-12):
            best, best_j = np.clip(sig, lo, hi), j
    return best
