"""Joint reactions against a Newton–Euler balance written here, independent of symbio's
geometry, paths and formulations: for the upper limb with straight-line paths (every point
from the model file), each segment's centre-of-mass acceleration by hand from φ, φ̇, φ̈,
each muscle's forces on the bodies by hand from its points, and

    R_E = m₂ a_C₂ − m₂ g − F_muscles→S2,     R_S = m₁ a_C₁ − m₁ g − F_muscles→S1 + R_E

(R_J the force on the child from the parent at joint J). Checked for the reactions of the
joint-angle formulation (eq. 11) and of the natural one (from λ̂)."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import synthetic_trajectory
from symbio.solve import solve_motion

G = np.array([0.0, -9.81])


def _e(phi):  # the segment's axis (ξ) for absolute angle φ from the downward vertical
    return np.stack([np.sin(phi), -np.cos(phi)], axis=-1)


def _n(phi):  # its normal (η), anterior when hanging
    return np.stack([np.cos(phi), np.sin(phi)], axis=-1)


def _kinematics(model, traj):
    """Per body: origin position (K, 2) and angle (K,) with derivatives, by hand."""
    l1 = model.segment("S1").length
    phi, phid, phidd = traj.phi.T, traj.phi_d.T, traj.phi_dd.T
    rS, rSd, rSdd = traj.r_S, traj.r_S_d, traj.r_S_dd
    e1, n1 = _e(phi[0]), _n(phi[0])
    E = rS + l1 * e1
    Ed = rSd + l1 * phid[0][:, None] * n1
    Edd = rSdd + l1 * (phidd[0][:, None] * n1 - phid[0][:, None] ** 2 * e1)
    return {
        "S0": (rS, rSd, rSdd, np.zeros_like(phi[0]), np.zeros_like(phi[0]), np.zeros_like(phi[0])),
        "S1": (rS, rSd, rSdd, phi[0], phid[0], phidd[0]),
        "S2": (E, Ed, Edd, phi[1], phid[1], phidd[1]),
    }


def _point(kin, body, at):
    o, od, odd, phi, phid, phidd = kin[body]
    xi, eta = at
    if body == "S0":  # support points: offsets in its non-rotating frame
        return o + np.array([xi, eta]), odd
    e, n = _e(phi), _n(phi)
    p = o + xi * e + eta * n
    a = odd + phidd[:, None] * (xi * n - eta * e) - phid[:, None] ** 2 * (xi * e + eta * n)
    return p, a


def _muscle_forces(model, kin, force):
    """Force of all muscles on each body (K, 2), from straight pieces between the points."""
    out = {b: np.zeros((force.shape[0], 2)) for b in kin}
    for i, m in enumerate(model.muscles):
        pts = list(m.path.points)  # origin, via points, insertion
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            if a.body == b.body:
                continue  # a piece on one body: its pulls cancel
            pa, _ = _point(kin, a.body, a.at)
            pb, _ = _point(kin, b.body, b.at)
            u = (pb - pa) / np.linalg.norm(pb - pa, axis=1, keepdims=True)
            out[a.body] += force[:, i : i + 1] * u  # the piece pulls a towards b
            out[b.body] -= force[:, i : i + 1] * u
    return out


@pytest.fixture(scope="module")
def model():
    return load_model("upper_limb_points")


@pytest.mark.parametrize("coords", ["joint_angles", "natural"])
def test_reactions_balance_each_segment(model, coords):
    traj = synthetic_trajectory(model, task="overhead", frames=40)
    sol = solve_motion(model, traj, coords=coords)
    ok = sol.status == "optimal"
    assert ok.sum() >= 20
    kin = _kinematics(model, traj)
    F = _muscle_forces(model, kin, np.nan_to_num(sol.force))
    m1, m2 = model.segment("S1").mass, model.segment("S2").mass
    a1 = _point(kin, "S1", model.segment("S1").com)[1]
    a2 = _point(kin, "S2", model.segment("S2").com)[1]
    R_E = m2 * a2 - m2 * G - F["S2"]
    R_S = m1 * a1 - m1 * G - F["S1"] + R_E
    scale = float(np.max(np.abs(R_S[ok])))
    np.testing.assert_allclose(sol.reactions["E"][ok], R_E[ok], atol=1e-9 * scale)
    np.testing.assert_allclose(sol.reactions["S"][ok], R_S[ok], atol=1e-9 * scale)
