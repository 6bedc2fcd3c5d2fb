"""Sanity tests of the Pinocchio reference (pinocchio_reference.py) and of the chain
builder, independent of symbio's symbolic mechanics.

The reference is checked against closed forms (single pendulum, two-link Lagrangian in
absolute angles), against symbio's own numeric kinematics (forward kinematics, and the
mass matrix, gravity, Coriolis and load terms rebuilt from point positions and Jacobians),
and for the moving support against the equivalent change of gravity.
"""

# ruff: noqa: E402  (the imports follow the skip when Pinocchio is missing)
from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is a test extra")

from symbio.geometry.frames import absolute_angles, frames_from_relative_angles
from symbio.geometry.posture import moment_arm as symbio_moment_arm
from symbio.model import (
    ConstantMomentArm,
    EffectivePath,
    Model,
    Point,
    PointsPath,
    PolynomialMomentArm,
    build_model,
    load_model,
    model_to_document,
)
from symbio.model.library import (
    INCLUDED_ANGLE_RANGE,
    JOINT_RANGE,
    POINTS_THETA_RANGE,
    POLYNOMIAL_THETA_RANGE,
    planar_chain,
)
from tests.formulations import pinocchio_reference as ref

ROOT = Path(__file__).resolve().parents[2]
UPPER_LIMB = ROOT / "symbio" / "models" / "upper_limb.toml"


def rot(phi: float) -> np.ndarray:
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s], [s, c]])


def pin_vec(at) -> np.ndarray:
    """Local (ξ, η) → planar body coordinates (η, −ξ)."""
    return np.array([at[1], -at[0]], float)


def cross2(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def perp(v) -> np.ndarray:
    """ẑ × v."""
    return np.array([-v[1], v[0]])


def chain_document(specs, *, base_at=(0.0, 0.0), position=(0.0, 0.0), gravity=9.81,
                   motion="fixed", joint_at=None):
    """A serial chain document without muscles; ``specs`` = [(m, l, (ξ, η), J), …]."""
    segs, joints = {}, {}
    for k, (mass, length, com, inertia) in enumerate(specs, start=1):
        segs[f"B{k}"] = {"mass": mass, "length": length, "com": list(com), "inertia": inertia}
        j = {"parent": "G" if k == 1 else f"B{k - 1}", "child": f"B{k}"}
        if k == 1:
            j["at"] = list(base_at)
        elif joint_at is not None:
            j["at"] = list(joint_at[k - 2])
        joints[f"Q{k}"] = j
    return {
        "model": {"name": "chain", "gravity": gravity},
        "support": {"name": "G", "motion": motion, "position": list(position)},
        "segments": segs,
        "joints": joints,
    }


def frames(model: Model, theta: dict, support_position=None):
    """(origin, φ) of every body from symbio's geometry."""
    f = frames_from_relative_angles(model, theta, support_position)
    origin = {b: np.array(fr.origin, float) for b, fr in f.bodies.items()}
    return origin, {b: float(fr.angle) for b, fr in f.bodies.items()}


def symbio_point(model: Model, theta: dict, point: Point, support_position) -> np.ndarray:
    f = frames_from_relative_angles(model, theta, support_position)
    return np.array(f.point(point.body, point.at), float)


def theta_dict(model: Model, theta) -> dict[str, float]:
    return {model.parent_joint(s.name).name: float(t) for s, t in zip(model.segments, theta,
                                                                      strict=True)}


def point_jacobian(model: Model, theta, point: Point) -> np.ndarray:
    """Exact ∂P/∂θ (2×n) from symbio's kinematics: a point distal to joint k moves with
    ẑ × (P − J_k) per unit θ̇_k."""
    th = theta_dict(model, theta)
    origin, _ = frames(model, th)
    p = symbio_point(model, th, point, model.support.position)
    up = model.ancestors(point.body)
    jac = np.zeros((2, model.dof))
    for k, seg in enumerate(model.segments):
        if seg.name in up:
            jac[:, k] = perp(p - origin[seg.name])
    return jac


def angle_jacobian(model: Model) -> np.ndarray:
    """∂φ/∂θ (n×n): φ_i is the sum of θ over the joints above segment i."""
    names = [s.name for s in model.segments]
    out = np.zeros((model.dof, model.dof))
    for i, s in enumerate(model.segments):
        for b in model.ancestors(s.name)[:-1]:
            out[i, names.index(b)] = 1.0
    return out


def mass_points(model: Model):
    """(mass, point) of every segment CoM and point mass."""
    out = [(s.mass, Point(s.name, s.com)) for s in model.segments]
    out += [(p.mass, Point(p.body, p.at)) for p in model.point_masses]
    return out


def explicit_mass_matrix(model: Model, theta) -> np.ndarray:
    """M_θ = Σ m J_Cᵀ J_C + Σ J_C,rot (∂φ/∂θ)ᵀ(∂φ/∂θ), from symbio kinematics only."""
    dphi = angle_jacobian(model)
    m = np.zeros((model.dof, model.dof))
    for mass, pt in mass_points(model):
        jc = point_jacobian(model, theta, pt)
        m += mass * jc.T @ jc
    for i, s in enumerate(model.segments):
        m += s.inertia * np.outer(dphi[i], dphi[i])
    return m


def kinetic_energy(model: Model, theta, theta_d, h=1e-6) -> float:
    """T from finite-difference velocities of symbio's point positions."""
    theta, theta_d = np.asarray(theta, float), np.asarray(theta_d, float)
    plus, minus = theta_dict(model, theta + h * theta_d), theta_dict(model, theta - h * theta_d)
    pos = model.support.position
    t = 0.0
    for mass, pt in mass_points(model):
        v = (symbio_point(model, plus, pt, pos) - symbio_point(model, minus, pt, pos)) / (2 * h)
        t += 0.5 * mass * float(v @ v)
    omega = angle_jacobian(model) @ theta_d
    t += 0.5 * sum(s.inertia * w**2 for s, w in zip(model.segments, omega, strict=True))
    return t


def random_states(n, count, rng, scale=1.5):
    for _ in range(count):
        yield (rng.uniform(-scale, scale, n), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n))


# =======================================================================================
# (a) closed forms
# =======================================================================================
def test_single_pendulum_matches_closed_form():
    rng = np.random.default_rng(1)
    for _ in range(5):
        mass, length = rng.uniform(0.5, 5), rng.uniform(0.2, 0.5)
        xi, eta = rng.uniform(0.2, 0.8) * length, rng.uniform(-0.1, 0.1) * length
        jc, g = rng.uniform(0.01, 0.1), rng.uniform(5, 15)
        model = build_model(
            chain_document([(mass, length, (xi, eta), jc)], base_at=tuple(rng.normal(0, 0.1, 2)),
                           position=tuple(rng.normal(0, 0.5, 2)), gravity=g)
        )
        i_s = jc + mass * (xi**2 + eta**2)
        for th, thd, thdd in random_states(1, 4, rng, scale=3.0):
            # V = m g y_C, y_C = −ξ cos φ + η sin φ ⇒ ∂V/∂φ = m g (ξ sin φ + η cos φ)
            expected = i_s * thdd[0] + mass * g * (xi * math.sin(th[0]) + eta * math.cos(th[0]))
            got = ref.inverse_dynamics_relative(model, th, thd, thdd)
            assert got.shape == (1,)
            assert got[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)
            # one segment hanging from the support: φ = θ
            got_abs = ref.inverse_dynamics_absolute(model, th, thd, thdd)
            assert got_abs[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        assert ref.mass_matrix_relative(model, [0.3])[0, 0] == pytest.approx(i_s, rel=1e-13)


def test_pendulum_sign_hanging_and_horizontal():
    # A uniform rod along ξ, held horizontal anterior (φ = +90°): gravity pulls it back
    # down, so holding it needs τ = +m g ξ_C; hanging (φ = 0) needs nothing.
    model = build_model(chain_document([(2.0, 0.4, (0.2, 0.0), 0.03)]))
    assert ref.inverse_dynamics_relative(model, [math.pi / 2], [0], [0])[0] == pytest.approx(
        2.0 * 9.81 * 0.2, rel=1e-12)
    assert abs(ref.inverse_dynamics_relative(model, [0.0], [0], [0])[0]) < 1e-12


def two_link_absolute(p, phi, phi_d, phi_dd):
    """Closed-form Lagrangian of a two-link chain in absolute angles φ (see module doc).

    T = ½ M11 φ̇1² + ½ M22 φ̇2² + f(φ2 − φ1) φ̇1 φ̇2 with f(δ) = m2 p_E·R(δ) c2, so
    τ1 = M11 φ̈1 + f φ̈2 + f′ φ̇2² + ∂V/∂φ1 and τ2 = M22 φ̈2 + f φ̈1 − f′ φ̇1² + ∂V/∂φ2.
    """
    (m1, _, com1, j1), (m2, _, com2, j2) = p["specs"]
    g, pe = p["g"], pin_vec(p["joint_at"])
    c1, c2 = pin_vec(com1), pin_vec(com2)
    delta = phi[1] - phi[0]
    f = m2 * pe @ rot(delta) @ c2
    fp = m2 * pe @ perp(rot(delta) @ c2)
    mphi = np.array([[j1 + m1 * c1 @ c1 + m2 * pe @ pe, f], [f, j2 + m2 * c2 @ c2]])
    # ∂/∂φ of the height of R(φ) v is the x component of R(φ) v
    dv = g * np.array([m1 * (rot(phi[0]) @ c1)[0] + m2 * (rot(phi[0]) @ pe)[0],
                       m2 * (rot(phi[1]) @ c2)[0]])
    tau = mphi @ phi_dd + np.array([fp * phi_d[1] ** 2, -fp * phi_d[0] ** 2]) + dv
    return mphi, tau


def test_two_link_closed_form_absolute_and_relative():
    rng = np.random.default_rng(2)
    specs = [(3.2, 0.311, (0.184, -0.016), 0.035), (5.2, 0.295, (0.256, -0.005), 0.022)]
    joint_at = (0.311, 0.012)  # elbow slightly off the arm's axis
    p = {"specs": specs, "g": 9.81, "joint_at": joint_at}
    model = build_model(chain_document(specs, base_at=(0.05, -0.02), position=(0.3, 1.2),
                                       joint_at=[joint_at]))
    a = np.array([[1.0, 0.0], [-1.0, 1.0]])
    a_inv = np.linalg.inv(a)
    assert np.array_equal(ref.relative_from_absolute(model), a)
    for phi, phi_d, phi_dd in random_states(2, 6, rng, scale=2.5):
        mphi, tau_phi = two_link_absolute(p, phi, phi_d, phi_dd)
        got = ref.inverse_dynamics_absolute(model, phi, phi_d, phi_dd)
        np.testing.assert_allclose(got, tau_phi, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(ref.mass_matrix_absolute(model, phi), mphi, rtol=1e-12)
        # relative coordinates: θ = A φ, τ_θ = A⁻ᵀ τ_φ, M_θ = A⁻ᵀ M_φ A⁻¹
        theta = a @ phi
        got_rel = ref.inverse_dynamics_relative(model, theta, a @ phi_d, a @ phi_dd)
        np.testing.assert_allclose(got_rel, a_inv.T @ tau_phi, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(ref.mass_matrix_relative(model, theta),
                                   a_inv.T @ mphi @ a_inv, rtol=1e-12)
        # dict arguments, keyed by joint (θ) and segment (φ) names
        by_name = ref.inverse_dynamics_absolute(model, {"B1": phi[0], "B2": phi[1]},
                                                phi_d, phi_dd)
        np.testing.assert_array_equal(by_name, got)


def test_two_link_mass_matrix_from_kinetic_energy():
    """M(q) from T(q, q̇) by polarization, T from finite-difference velocities of symbio's
    kinematics, against pin.crba (through mass_matrix_relative)."""
    rng = np.random.default_rng(3)
    model = planar_chain(2, muscles_per_segment=0, seed=5)
    for theta in rng.uniform(-2, 2, (4, 2)):
        e = np.eye(2)
        t = [kinetic_energy(model, theta, e[i]) for i in range(2)]  # T(e_i) = ½ M_ii
        m_ke = np.diag([2 * t[0], 2 * t[1]])
        m_ke[0, 1] = m_ke[1, 0] = kinetic_energy(model, theta, e[0] + e[1]) - t[0] - t[1]
        np.testing.assert_allclose(ref.mass_matrix_relative(model, theta), m_ke, rtol=1e-8)


# =======================================================================================
# (b) forward kinematics against symbio.geometry
# =======================================================================================
@pytest.mark.parametrize("which", ["chain5", "upper_limb", "offset_chain"])
def test_forward_kinematics_matches_symbio(which):
    if which == "chain5":
        model = planar_chain(5, extras=True)
    elif which == "upper_limb":
        model = load_model(UPPER_LIMB)
    else:
        model = build_model(chain_document(
            [(1.0, 0.3, (0.1, 0.02), 0.01), (2.0, 0.25, (0.1, -0.03), 0.02),
             (1.5, 0.2, (0.12, 0.01), 0.01)],
            base_at=(0.07, -0.04), position=(0.5, 1.0),
            joint_at=[(0.28, 0.03), (0.22, -0.02)]))
    rng = np.random.default_rng(4)
    points = list(model.iter_bodies_points())
    points += [Point(s.name, s.com) for s in model.segments]
    points += [Point(s.name, (s.length, 0.0)) for s in model.segments]
    points += [Point(b, tuple(rng.normal(0, 0.2, 2))) for b in model.body_names]
    for _ in range(10):
        theta = rng.uniform(-math.pi, math.pi, model.dof)
        support = rng.normal(0, 0.5, 2)
        th = theta_dict(model, theta)
        for pt in points:
            got = ref.point_position(model, theta, pt, support)
            np.testing.assert_allclose(got, symbio_point(model, th, pt, support), atol=1e-13)
        origin, _ = frames(model, th, support)
        for j in model.joints:  # joint centres: the child's proximal end
            np.testing.assert_allclose(
                ref.point_position(model, theta, Point(j.child, (0.0, 0.0)), support),
                origin[j.child], atol=1e-13)
        phi = absolute_angles(model, th)
        for body, angle in ref.body_angles(model, theta).items():
            assert math.remainder(angle - phi[body], 2 * math.pi) == pytest.approx(0, abs=1e-12)


def test_pinocchio_model_layout():
    model = load_model(UPPER_LIMB)
    pm, info = ref.pinocchio_model(model)
    assert pm.nq == pm.nv == 4
    assert [pm.names[i] for i in range(1, pm.njoints)] == ["support_x", "support_y", "S", "E"]
    assert info.coordinates == ("S", "E") and info.q_index == {"S": 2, "E": 3}
    np.testing.assert_allclose(pm.gravity.linear, [0.0, -9.81, 0.0])
    # masses: segment inertias (and nothing on the prismatic joints)
    assert [pm.inertias[i].mass for i in range(pm.njoints)] == [0.0, 0.0, 0.0, 3.2, 5.2]
    np.testing.assert_allclose(pm.inertias[4].lever, [-0.005, -0.256, 0.0])
    np.testing.assert_allclose(pm.jointPlacements[4].translation, [0.0, -0.311, 0.0])
    # point masses are lumped into their segment's inertia
    chain = planar_chain(3, extras=True)
    pmc, infoc = ref.pinocchio_model(chain)
    for seg in chain.segments:
        extra = sum(p.mass for p in chain.point_masses if p.body == seg.name)
        assert pmc.inertias[infoc.body_joint[seg.name]].mass == pytest.approx(seg.mass + extra)
    assert len(chain.point_masses) == 2


# =======================================================================================
# full dynamics against symbio kinematics: M, gravity, Coriolis, loads
# =======================================================================================
def test_mass_matrix_matches_explicit_formula():
    rng = np.random.default_rng(5)
    for model in (planar_chain(5, extras=True), load_model(UPPER_LIMB)):
        for theta in rng.uniform(-2, 2, (4, model.dof)):
            np.testing.assert_allclose(ref.mass_matrix_relative(model, theta),
                                       explicit_mass_matrix(model, theta), rtol=1e-12,
                                       atol=1e-13)
            a = ref.relative_from_absolute(model)
            phi = np.linalg.solve(a, theta)
            np.testing.assert_allclose(ref.mass_matrix_absolute(model, phi),
                                       a.T @ explicit_mass_matrix(model, theta) @ a,
                                       rtol=1e-12, atol=1e-13)


def test_gravity_and_loads_match_virtual_work():
    """τ(q, 0, 0) = −Σ m J_Cᵀ g − Σ J_Pᵀ F (gravity vector (0, −g))."""
    rng = np.random.default_rng(6)
    model = planar_chain(6, extras=True, seed=2)
    assert model.loads and model.point_masses
    zero = np.zeros(model.dof)
    gvec = np.array([0.0, -model.gravity])
    for theta in rng.uniform(-2, 2, (4, model.dof)):
        f_g = sum(mass * point_jacobian(model, theta, pt).T @ gvec
                  for mass, pt in mass_points(model))
        f_loads = sum(point_jacobian(model, theta, Point(ld.body, ld.at)).T @ np.asarray(ld.force)
                      for ld in model.loads)
        got_g = ref.inverse_dynamics_relative(model, theta, zero, zero, loads=False)
        np.testing.assert_allclose(got_g, -f_g, rtol=1e-11, atol=1e-11)
        got = ref.inverse_dynamics_relative(model, theta, zero, zero)
        np.testing.assert_allclose(got, -f_g - f_loads, rtol=1e-11, atol=1e-11)
        assert np.max(np.abs(got - got_g)) > 1e-3  # the loads do matter here


def test_velocity_terms_match_christoffel():
    """d(q, q̇)_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k, with M from the explicit
    (symbio kinematics) formula and its derivatives by central differences."""
    rng = np.random.default_rng(7)
    model = planar_chain(4, seed=3, muscles_per_segment=1)
    n, h = model.dof, 1e-5
    zero = np.zeros(n)
    for theta, theta_d, _ in random_states(n, 3, rng, scale=2.0):
        dm = np.empty((n, n, n))  # dm[k] = ∂M/∂θ_k
        for k in range(n):
            e = np.eye(n)[k] * h
            dm[k] = (explicit_mass_matrix(model, theta + e)
                     - explicit_mass_matrix(model, theta - e)) / (2 * h)
        d = (np.einsum("kij,j,k->i", dm, theta_d, theta_d)
             - 0.5 * np.einsum("ijk,j,k->i", dm, theta_d, theta_d))
        got = ref.inverse_dynamics_relative(model, theta, theta_d, zero, gravity=(0.0, 0.0))
        np.testing.assert_allclose(got, d, rtol=1e-6, atol=1e-8)
        assert np.max(np.abs(got)) > 0.1


def test_inverse_dynamics_is_linear_in_acceleration():
    rng = np.random.default_rng(8)
    model = planar_chain(5, extras=True, seed=4)
    for theta, theta_d, theta_dd in random_states(model.dof, 3, rng):
        base = ref.inverse_dynamics_relative(model, theta, theta_d, np.zeros(model.dof))
        full = ref.inverse_dynamics_relative(model, theta, theta_d, theta_dd)
        np.testing.assert_allclose(full - base, explicit_mass_matrix(model, theta) @ theta_dd,
                                   rtol=1e-10, atol=1e-10)
        # absolute coordinates: τ_φ = Aᵀ τ_θ with θ = A φ
        a = ref.relative_from_absolute(model)
        phi, phi_d, phi_dd = (np.linalg.solve(a, x) for x in (theta, theta_d, theta_dd))
        np.testing.assert_allclose(ref.inverse_dynamics_absolute(model, phi, phi_d, phi_dd),
                                   a.T @ full, rtol=1e-12, atol=1e-11)


# =======================================================================================
# (c) support acceleration = change of gravity
# =======================================================================================
def test_support_acceleration_is_an_inertial_force_on_a_pendulum():
    rng = np.random.default_rng(9)
    mass, xi, eta, jc, g = 2.5, 0.2, 0.03, 0.02, 9.81
    model = build_model(chain_document([(mass, 0.4, (xi, eta), jc)], gravity=g,
                                       motion="prescribed"))
    i_s = jc + mass * (xi**2 + eta**2)
    for th, thd, thdd in random_states(1, 5, rng, scale=3.0):
        acc, vel = rng.normal(0, 5, 2), rng.normal(0, 2, 2)
        r_c = rot(th[0]) @ pin_vec((xi, eta))  # CoM relative to the hinge
        g_eff = np.array([0.0, -g]) - acc
        expected = i_s * thdd[0] - mass * cross2(r_c, g_eff)
        got = ref.inverse_dynamics_relative(model, th, thd, thdd, support_acc=acc,
                                            support_vel=vel)
        assert got[0] == pytest.approx(expected, rel=1e-12, abs=1e-12)
        fixed = ref.inverse_dynamics_relative(model, th, thd, thdd)
        if np.linalg.norm(acc) > 0.5:  # it does change the torque
            assert abs(got[0] - fixed[0]) > 1e-6


def test_support_acceleration_equals_gravity_change_on_a_chain():
    rng = np.random.default_rng(10)
    model = planar_chain(4, extras=True, seed=6)
    g = np.array([0.0, -model.gravity])
    for theta, theta_d, theta_dd in random_states(model.dof, 4, rng):
        acc, vel, pos = rng.normal(0, 5, 2), rng.normal(0, 2, 2), rng.normal(0, 1, 2)
        moving = ref.inverse_dynamics_relative(model, theta, theta_d, theta_dd,
                                               support_acc=acc, support_vel=vel,
                                               support_position=pos)
        shifted = ref.inverse_dynamics_relative(model, theta, theta_d, theta_dd,
                                                gravity=g - acc)
        np.testing.assert_allclose(moving, shifted, rtol=1e-11, atol=1e-11)
        # neither the support velocity nor its position matters
        still = ref.inverse_dynamics_relative(model, theta, theta_d, theta_dd, support_acc=acc)
        np.testing.assert_allclose(moving, still, rtol=1e-11, atol=1e-11)


def test_support_force_balances_the_chain_at_rest():
    """At rest the support must supply F_S = m_tot (a_S − g) − Σ F_loads."""
    rng = np.random.default_rng(11)
    model = planar_chain(3, extras=True, seed=7)
    m_tot = sum(s.mass for s in model.segments) + sum(p.mass for p in model.point_masses)
    loads = sum(np.asarray(ld.force) for ld in model.loads)
    zero = np.zeros(model.dof)
    for theta in rng.uniform(-2, 2, (3, model.dof)):
        acc = rng.normal(0, 3, 2)
        full = ref.inverse_dynamics_relative(model, theta, zero, zero, support_acc=acc,
                                             include_support=True)
        assert full.shape == (model.dof + 2,)
        expected = m_tot * (acc - np.array([0.0, -model.gravity])) - loads
        np.testing.assert_allclose(full[:2], expected, rtol=1e-12)
        full_abs = ref.inverse_dynamics_absolute(
            model, np.linalg.solve(ref.relative_from_absolute(model), theta), zero, zero,
            support_acc=acc, include_support=True)
        np.testing.assert_allclose(full_abs[:2], expected, rtol=1e-12)


# =======================================================================================
# (d) the chain builder
# =======================================================================================
@pytest.mark.parametrize("n", [2, 3, 6, 10, 20])
def test_planar_chain_structure(n):
    model = planar_chain(n)
    assert model.dof == n and len(model.segments) == n and len(model.joints) == n
    assert [s.name for s in model.segments] == [f"S{k}" for k in range(1, n + 1)]
    assert all(j.range == JOINT_RANGE for j in model.joints)
    assert all(j.range[0] <= model.reference_posture[j.name] <= j.range[1] for j in model.joints)
    assert model.support.motion == "prescribed"
    assert len(model.muscles) == 3 * n
    for k in range(1, n + 1):
        own = [m for m in model.muscles if m.name.startswith(f"m{k}_")]
        assert len(own) == 3
    kinds = {m.path.type for m in model.muscles}
    assert kinds == {"points", "effective"}
    spans = [len(model.crossed_joints(m)) for m in model.muscles]
    assert set(spans) == {1, 2} and spans.count(2) == n
    for m in model.muscles:
        crossed = model.crossed_joints(m)
        if len(crossed) == 2:  # two consecutive joints
            idx = [int(j[1:]) for j in crossed]
            assert idx[1] == idx[0] + 1
        assert model.stress_min == pytest.approx(1e4) and m.stress_min == pytest.approx(1e4)
        assert 5e5 <= m.stress_max <= 1e6 and m.pcsa > 0
    for kind, action in itertools.product(("points", "effective"), ("flexor", "extensor")):
        assert any(m.path.type == kind and action in m.full_name for m in model.muscles
                   if len(model.crossed_joints(m)) == 1)
    for s in model.segments:
        assert 0.5 <= s.mass <= 5 and 0.2 <= s.length <= 0.5
        assert 0.35 * s.length <= s.com[0] <= 0.6 * s.length and s.com[1] != 0.0
        assert 0.7 <= s.inertia / (s.mass * s.length**2 / 12) <= 1.3
    assert not model.point_masses and not model.loads
    # it round-trips through its document and builds a Pinocchio model with n dof
    assert build_model(model_to_document(model)) == model
    pm, _ = ref.pinocchio_model(model)
    assert pm.nv == n + 2


def test_planar_chain_options_and_determinism():
    assert planar_chain(4) == planar_chain(4)
    assert planar_chain(4) != planar_chain(4, seed=1)
    assert planar_chain(3, moving_support=False).support.motion == "fixed"
    assert len(planar_chain(3, muscles_per_segment=5).muscles) == 15
    assert planar_chain(3, muscles_per_segment=0).muscles == ()
    single = planar_chain(1)
    assert single.dof == 1 and {m.path.type for m in single.muscles} == {"points", "effective"}
    extra = planar_chain(4, extras=True)
    assert len(extra.point_masses) == 2 and len(extra.loads) == 2
    assert extra.segments == planar_chain(4).segments
    with pytest.raises(ValueError):
        planar_chain(0)


def test_planar_chain_moment_arms_have_the_sign_of_their_action():
    grid_points = np.linspace(*POINTS_THETA_RANGE, 7)
    grid_poly = np.linspace(*POLYNOMIAL_THETA_RANGE, 25)
    for seed in range(4):
        model = planar_chain(5, muscles_per_segment=6, seed=seed)
        for m in model.muscles:
            crossed = model.crossed_joints(m)
            if isinstance(m.path, PointsPath):
                want = 1.0 if " flexor " in m.full_name else -1.0
                for values in itertools.product(grid_points, repeat=len(crossed)):
                    theta = dict(model.reference_posture, **dict(zip(crossed, values,
                                                                     strict=True)))
                    for j in crossed:
                        assert want * symbio_moment_arm(model, theta, m, j) > 1e-3, (m.name, j)
                continue
            assert isinstance(m.path, EffectivePath)
            origin = m.path.origin
            for c in m.path.crossings:
                r = [c.moment_arm.magnitude(t) for t in grid_poly]
                assert min(r) > 0
                if isinstance(c.moment_arm, PolynomialMomentArm):
                    assert c.moment_arm.variable == "included_angle"
                    assert c.moment_arm.degree == 3
                else:
                    assert isinstance(c.moment_arm, ConstantMomentArm)
                # the effective origin lies farther from the crossed joint than the arm
                if model.joint(c.joint).parent == origin.body:
                    at = np.asarray(model.joint(c.joint).at) - np.asarray(origin.at)
                    assert np.linalg.norm(at) > max(r)
    lo, hi = INCLUDED_ANGLE_RANGE
    assert lo == pytest.approx(math.pi / 6) and hi == pytest.approx(7 * math.pi / 6)
