"""Trajectory: θ and natural coordinates x, ẋ, ẍ derived exactly from φ and r_S."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symbio.formulations import formulation
from symbio.geometry.frames import frames_from_relative_angles
from symbio.geometry.posture import point_position
from symbio.geometry.tree import natural_layout
from symbio.model import Point
from symbio.motion import MotionError, Trajectory, trajectory_from_angles
from tests.motion._util import ROOT, chain, upper

OMEGA = np.array([2.1, 3.3, 1.7])
PHASE = np.array([0.3, -0.8, 1.1])


def analytic(model, t):
    """A smooth motion with exact derivatives: φᵢ = 0.4 + 0.7 sin(ωᵢt + cᵢ), r_S moving."""
    n = model.dof
    w, c = OMEGA[:n], PHASE[:n]
    arg = np.outer(t, w) + c
    phi, phi_d, phi_dd = 0.4 + 0.7 * np.sin(arg), 0.7 * w * np.cos(arg), -0.7 * w**2 * np.sin(arg)
    r = np.column_stack([0.01 * np.sin(2 * t), 0.02 + 0.005 * np.cos(3 * t)])
    rd = np.column_stack([0.02 * np.cos(2 * t), -0.015 * np.sin(3 * t)])
    rdd = np.column_stack([-0.04 * np.sin(2 * t), -0.045 * np.cos(3 * t)])
    if model.support.motion == "fixed":
        return phi, phi_d, phi_dd, None, None, None
    return phi, phi_d, phi_dd, r, rd, rdd


def natural(traj):
    """(x, ẋ, ẍ) of the natural coordinates of ``traj``."""
    return formulation("natural", traj.model).coordinates(traj)


def natural_point(traj, name):
    """Position, velocity, acceleration (each (K, 2)) of the natural point ``name``."""
    k = natural_layout(traj.model).point_names.index(name)
    return tuple(a[:, 2 * k : 2 * k + 2] for a in natural(traj))


MODELS = {
    "upper": upper,
    "chain": lambda: chain(False),
    "chain_prescribed": lambda: chain(True),
}


@pytest.mark.parametrize("name", list(MODELS))
def test_layout_matches_mechanics(name):
    model = MODELS[name]()
    t = np.linspace(0, 1, 5)
    traj = Trajectory.from_angles(model, t, *analytic(model, t))
    names = natural_layout(model).point_names
    assert formulation("natural", model).coordinate_names() == [
        f"{c}_{p}" for p in names for c in ("x", "y")
    ]
    for a in natural(traj):
        assert a.shape == (5, 2 * len(names))


def test_layout_names_upper_and_chain():
    assert natural_layout(upper()).point_names == [
        "S",
        "S1_end",
        "S2_end",
    ]
    assert natural_layout(chain()).point_names == [
        "J1",
        "A_end",
        "J2",
        "C_end",
        "D_end",
    ]


@pytest.mark.parametrize("name", list(MODELS))
def test_natural_derivatives_by_finite_differences(name):
    model = MODELS[name]()
    t = np.linspace(0.0, 2.0, 7)
    h = 1e-5
    mid = Trajectory.from_angles(model, t, *analytic(model, t))
    plus = Trajectory.from_angles(model, t + h, *analytic(model, t + h))
    minus = Trajectory.from_angles(model, t - h, *analytic(model, t - h))
    x, x_d, x_dd = natural(mid)
    xp, xp_d, _ = natural(plus)
    xm, xm_d, _ = natural(minus)
    scale_v = np.max(np.abs(x_d)) + 1e-3
    scale_a = np.max(np.abs(x_dd)) + 1e-3
    np.testing.assert_allclose((xp - xm) / (2 * h), x_d, atol=1e-8 * scale_v)
    np.testing.assert_allclose((xp_d - xm_d) / (2 * h), x_dd, atol=1e-8 * scale_a)
    # and of θ (linear in φ)
    np.testing.assert_allclose((plus.theta - minus.theta) / (2 * h), mid.theta_d, atol=1e-8)


@pytest.mark.parametrize("name", list(MODELS))
def test_positions_match_model_kinematics(name):
    model = MODELS[name]()
    t = np.linspace(0.0, 2.0, 6)
    traj = Trajectory.from_angles(model, t, *analytic(model, t))
    x = natural(traj)[0]
    layout = natural_layout(model)
    for k in range(t.size):
        theta = dict(zip(traj.joint_names, traj.theta[k], strict=True))
        f = frames_from_relative_angles(model, theta, traj.r_S[k])
        for i, (pname, body, at) in enumerate(layout.points):
            # seed 004 eq. 3, written out: x = x_P + ξ sin φ + η cos φ, y = y_P − ξ cos φ + η sin φ
            phi, (xi, eta) = f[body].angle, at
            want = np.add(
                f[body].origin,
                (
                    xi * math.sin(phi) + eta * math.cos(phi),
                    -xi * math.cos(phi) + eta * math.sin(phi),
                ),
            )
            np.testing.assert_allclose(x[k, 2 * i : 2 * i + 2], want, atol=1e-14)
            assert layout.point_names[i] == pname
        assert np.allclose([f[s].angle for s in traj.segment_names], traj.phi[k], atol=1e-14)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2))
def test_upper_limb_points_match_point_position(phi):
    """At the nominal support position, x equals symbio.geometry.posture.point_position."""
    model = upper()
    traj = Trajectory.from_angles(
        model, np.array([0.0]), np.array([phi]), np.zeros((1, 2)), np.zeros((1, 2))
    )
    theta = {"S": phi[0], "E": phi[1] - phi[0]}
    np.testing.assert_allclose(
        natural_point(traj, "S")[0][0],
        point_position(model, theta, Point("S1", (0, 0))),
        atol=1e-14,
    )
    np.testing.assert_allclose(
        natural_point(traj, "S1_end")[0][0],
        point_position(model, theta, Point("S1", (0.311, 0))),
        atol=1e-14,
    )
    np.testing.assert_allclose(
        natural_point(traj, "S2_end")[0][0],
        point_position(model, theta, Point("S2", (0.295, 0))),
        atol=1e-14,
    )
    assert np.allclose(traj.theta[0], [phi[0], phi[1] - phi[0]])


def test_coordinates_and_support_inputs():
    model = upper()
    t = np.linspace(0, 1, 4)
    traj = Trajectory.from_angles(model, t, *analytic(model, t))
    q, qd, qdd = formulation("relative", model).coordinates(traj)
    assert np.allclose(q[:, 1], traj.phi[:, 1] - traj.phi[:, 0])
    layout = natural_layout(model)
    exact = traj.points([(body, at) for _, body, at in layout.points])
    for got, want in zip(natural(traj), exact, strict=True):
        np.testing.assert_array_equal(got, want)
    u = traj.support_inputs()
    assert u.shape == (4, 6)
    assert np.allclose(u[:, 4:], traj.r_S_dd)
    with pytest.raises(ValueError, match="coordinate set"):
        formulation("no_such_set", model)
    assert "W" not in layout.point_names
    with pytest.raises(ValueError):
        natural_point(traj, "W")


def test_relative_input_and_errors():
    model = upper()
    t = np.linspace(0, 1, 4)
    phi, phi_d, phi_dd, r, rd, rdd = analytic(model, t)
    theta = np.column_stack([phi[:, 0], phi[:, 1] - phi[:, 0]])
    theta_d = np.column_stack([phi_d[:, 0], phi_d[:, 1] - phi_d[:, 0]])
    theta_dd = np.column_stack([phi_dd[:, 0], phi_dd[:, 1] - phi_dd[:, 0]])
    a = trajectory_from_angles(
        model, t, theta, theta_d, theta_dd, relative=True, r_S=r, r_S_d=rd, r_S_dd=rdd
    )
    b = Trajectory.from_angles(model, t, phi, phi_d, phi_dd, r, rd, rdd)
    np.testing.assert_allclose(natural(a)[2], natural(b)[2], atol=1e-14)
    with pytest.raises(MotionError, match="both"):
        Trajectory.from_angles(model, t, phi, phi_d, phi_dd, r, None, None)
    with pytest.raises(MotionError, match="shape"):
        Trajectory.from_angles(model, t, phi[:, :1], phi_d, phi_dd)
    fixed = chain(False)
    p3 = np.zeros((4, 3))
    with pytest.raises(MotionError, match="fixed"):
        Trajectory.from_angles(fixed, t, p3, p3, p3, r, rd, rdd)


def test_other_model_files_layout():
    from symbio.model import load_model

    for path in sorted((ROOT / "symbio" / "models").glob("*.toml")):
        model = load_model(path)
        t = np.linspace(0, 1, 3)
        traj = Trajectory.from_angles(model, t, *analytic(model, t))
        names = natural_layout(model).point_names
        assert formulation("natural", model).coordinate_names() == [
            f"{c}_{p}" for p in names for c in ("x", "y")
        ]
        assert natural(traj)[0].shape == (3, 2 * len(names))
