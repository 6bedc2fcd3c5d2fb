"""A hinge whose centre moves with its angle (OpenSim's CustomJoint knee), conditional and
moving path points, out-of-plane offsets (issue 16), in every coordinate set.

The five sets are independent derivations (projected joint coordinates, constrained
absolute and natural coordinates); their forces and joint reactions must agree. The
inverse dynamics is also checked against the virtual power of finite-differenced
motion, and moment arms against finite differences of the path length."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from symbio.formulations import derive
from symbio.formulations.numeric import Evaluator
from symbio.geometry.frames import frames_from_relative_angles
from symbio.geometry.posture import path_geometry
from symbio.model import load_model, set_parameter
from symbio.motion import load_motion
from symbio.solve import solve_motion

MODEL = Path(__file__).parents[1] / "data" / "moving_knee.toml"
SETS = ("joint_angles", "absolute_angles", "absolute", "natural", "matrix_r")


@pytest.fixture(scope="module")
def model():
    return load_model(MODEL)


def test_every_coordinate_set_gives_the_same_forces_and_reactions(model):
    traj = load_motion(model, "synthetic")
    assert np.ptp(traj.r_S[:, 1]) > 0  # the support translates
    sols = {c: solve_motion(model, traj, coords=c) for c in SETS}
    ref = sols["joint_angles"]
    assert np.all(ref.status == "optimal")
    for c, s in sols.items():
        assert np.all(s.status == "optimal"), c
        np.testing.assert_allclose(s.force, ref.force, rtol=0, atol=1e-8, err_msg=c)
        for j in ref.reactions:
            np.testing.assert_allclose(s.reactions[j], ref.reactions[j], rtol=0, atol=1e-8,
                                       err_msg=f"{c} {j}")


def test_inverse_dynamics_equals_the_virtual_power_of_the_motion(model):
    """Q_k = Σ m (a_C − g)·∂r_C/∂q_k + J α ∂φ/∂q_k, with a_C, α and the Jacobians by
    finite differences of the positions (the numeric frames), against M q̈ + d − f_g."""
    fixed = set_parameter(model, "support.motion", "fixed")
    eq = derive(fixed, "joint_angles")
    ev = Evaluator(eq)
    joints = [fixed.parent_joint(s.name).name for s in fixed.segments]
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = np.array([0.3, -1.0, 0.1]) + rng.uniform(-0.3, 0.3, 3)
        qd, qdd = rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
        tau = (ev(eq.mass_matrix, q=q) @ qdd + ev(eq.velocity_terms, q=q, qd=qd).ravel()
               - ev(eq.gravity, q=q).ravel())

        def place(qq):
            f = frames_from_relative_angles(fixed, dict(zip(joints, qq, strict=True)))
            return [(np.array(f.point(s.name, s.com), float), float(f[s.name].angle))
                    for s in fixed.segments]

        h, e = 1e-4, 1e-6
        now = place(q)
        ahead = place(q + qd * h + 0.5 * qdd * h * h)
        back = place(q - qd * h + 0.5 * qdd * h * h)
        Q = np.zeros(3)
        for i, s in enumerate(fixed.segments):
            a = (ahead[i][0] - 2 * now[i][0] + back[i][0]) / h**2
            alpha = (ahead[i][1] - 2 * now[i][1] + back[i][1]) / h**2
            for k in range(3):
                dq = np.zeros(3)
                dq[k] = e
                p, m = place(q + dq)[i], place(q - dq)[i]
                dr, dphi = (p[0] - m[0]) / (2 * e), (p[1] - m[1]) / (2 * e)
                Q[k] += s.mass * (a - np.array([0, -fixed.gravity])) @ dr + s.inertia * alpha * dphi
        np.testing.assert_allclose(tau, Q, rtol=0, atol=1e-5 * max(1.0, np.max(np.abs(Q))))


def test_the_knee_centre_moves_with_its_angle(model):
    """The centre follows its splines: at θ = 0 it is the joint's ``at``, flexed it is off
    that place by more than 5 mm (what that does to the inverse dynamics is checked in
    test_inverse_dynamics_equals_the_virtual_power_of_the_motion)."""
    knee = model.joint("knee")
    f0 = frames_from_relative_angles(model, {"knee": 0.0})
    f1 = frames_from_relative_angles(model, {"knee": -1.5})
    at0 = np.array(f0.joint_location("knee"), float)
    at1 = np.array(f1.joint_location("knee"), float)
    np.testing.assert_allclose(at0, knee.at, atol=1e-15)
    assert np.linalg.norm(at1 - at0) > 5e-3


def test_moment_arms_are_minus_the_length_derivative(model):
    """−∂l/∂θ by central differences, over postures where conditional points switch."""
    rng = np.random.default_rng(5)
    for _ in range(20):
        th = {"hip": rng.uniform(-0.4, 1.3), "knee": rng.uniform(-1.9, 0.05),
              "ankle": rng.uniform(-0.6, 0.5)}
        for mu in model.muscles:
            g = path_geometry(model, th, mu)
            for j, r in g.moment_arms.items():
                h = 1e-6
                up, down = dict(th), dict(th)
                up[j] += h
                down[j] -= h
                fd = -(path_geometry(model, up, mu).length
                       - path_geometry(model, down, mu).length) / (2 * h)
                assert abs(float(r) - float(fd)) < 1e-7, (mu.name, j, th)


def test_conditional_points_switch_at_their_range(model):
    """The vasti's via point is in the path only for knee angles in its range: the length
    is that of the path with or without it."""
    from symbio.model.types import Point

    vasti = model.muscle("vasti").path
    via = vasti.points[1]
    assert via.active is not None
    inside, outside = via.active.lo + 0.1, via.active.hi + 0.1
    for knee, with_via in ((inside, True), (outside, False)):
        th = {"knee": knee}
        f = frames_from_relative_angles(model, th)
        pts = [p for p in vasti.points if with_via or p.active is None]

        def where(p: Point, f=f, knee=knee):
            at = p.at if p.moving is None else p.moving.at(knee)
            return np.array([*f.point(p.body, at), p.z], float)

        expected = sum(np.linalg.norm(where(b) - where(a))
                       for a, b in zip(pts[:-1], pts[1:], strict=True))
        assert abs(path_geometry(model, th, "vasti").length - expected) < 1e-12


def test_scaling_keeps_the_moving_centre_in_proportion(model):
    from symbio.model.operations import scale_model as scale

    big = scale(model, length=2.0)
    for th in (-1.5, -0.3, 0.05):
        a = np.array(frames_from_relative_angles(model, {"knee": th}).joint_location("knee"),
                     float)
        b = np.array(frames_from_relative_angles(big, {"knee": th}).joint_location("knee"),
                     float)
        np.testing.assert_allclose(b, 2 * a, rtol=1e-14)


def test_the_three_targets_agree_on_conditional_and_moving_points(model):
    """C, NumPy and CasADi kernels of the moving-knee model (conditions print as
    ca.logic_and / logic_not for CasADi, && / ! in C) give the same lengths, moment arms and
    mass matrix, on both sides of the conditional points' ranges."""
    pytest.importorskip("casadi")
    from symbio.kernels import kernel_package

    pkg = kernel_package(model, ("joint_angles",))
    targets = {b: pkg.load(b) for b in ("c", "numpy", "casadi")}
    rng = np.random.default_rng(9)
    q = np.column_stack([rng.uniform(-0.4, 1.3, 40), rng.uniform(-1.9, 0.05, 40),
                         rng.uniform(-0.6, 0.5, 40)])
    assert np.any(q[:, 1] < -80 * np.pi / 180) and np.any(q[:, 1] > -45 * np.pi / 180)
    s = np.zeros((40, 6))
    s[:, 1] = 0.95
    for kernel, args in (("muscle_lengths", (q, s)), ("mass_matrix", (q,))):
        name = f"joint_angles_{kernel}"
        ref = np.asarray(getattr(targets["numpy"], name)(*args))
        for b in ("c", "casadi"):
            f = targets[b][name] if b == "casadi" else getattr(targets[b], name)
            if b == "casadi":
                import casadi as ca

                got = np.array([np.array(ca.DM(f(*[a[k] for a in args],
                                                   pkg.DEFAULT_PARAMETERS))).ravel()
                                for k in range(40)])
                got = got.reshape(ref.shape)
            else:
                got = np.asarray(f(*args))
            np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12, err_msg=f"{b} {kernel}")


def test_scaling_scales_a_path_in_three_dimensions(model):
    """Uniform scaling scales every path's 3-D length (z included)."""
    from symbio.model.operations import scale_model

    big = scale_model(model, length=2.0)
    th = {"hip": 0.4, "knee": -1.0, "ankle": 0.1}
    for mu in model.muscles:
        assert path_geometry(big, th, mu.name).length == pytest.approx(
            2 * path_geometry(model, th, mu.name).length, rel=1e-12), mu.name
