"""Trajectory: θ and natural coordinates x, ẋ, ẍ derived exactly from φ and r_S."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symbio.geometry.tree import natural_layout
from symbio.formulations.parameters import ModelSymbols
from symbio.model import Point
from symbio.geometry.posture import frames, local_to_global, point_position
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
    assert traj.natural_point_names == natural_layout(model, ModelSymbols(model)).point_names
    assert traj.x.shape == (5, 2 * len(traj.natural_point_names))


def test_layout_names_upper_and_chain():
    t = np.linspace(0, 1, 3)
    assert Trajectory.from_angles(upper(), t, *analytic(upper(), t)).natural_point_names == [
        "S",
        "S1_end",
        "S2_end",
    ]
    c = chain()
    assert Trajectory.from_angles(c, t, *analytic(c, t)).natural_point_names == [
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
    scale_v = np.max(np.abs(mid.x_d)) + 1e-3
    scale_a = np.max(np.abs(mid.x_dd)) + 1e-3
    np.testing.assert_allclose((plus.x - minus.x) / (2 * h), mid.x_d, atol=1e-8 * scale_v)
    np.testing.assert_allclose((plus.x_d - minus.x_d) / (2 * h), mid.x_dd, atol=1e-8 * scale_a)
    # and of θ (linear in φ)
    np.testing.assert_allclose((plus.theta - minus.theta) / (2 * h), mid.theta_d, atol=1e-8)


@pytest.mark.parametrize("name", list(MODELS))
def test_positions_match_model_kinematics(name):
    model = MODELS[name]()
    t = np.linspace(0.0, 2.0, 6)
    traj = Trajectory.from_angles(model, t, *analytic(model, t))
    for k in range(t.size):
        theta = dict(zip(traj.joint_names, traj.theta[k], strict=True))
        origin, phi = frames(model, theta, support_position=traj.r_S[k])
        for i, (pname, body, at) in enumerate(_points(model)):
            want = local_to_global(phi[body], origin[body], at)
            np.testing.assert_allclose(traj.x[k, 2 * i : 2 * i + 2], want, atol=1e-14)
            assert traj.natural_point_names[i] == pname
        assert np.allclose([phi[s] for s in traj.segment_names], traj.phi[k], atol=1e-14)


def _points(model):
    from symbio.motion import natural_points

    return natural_points(model)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=2, max_size=2))
def test_upper_limb_points_match_point_position(phi):
    """At the nominal support position, x equals symbio.model.kinematics.point_position."""
    model = upper()
    traj = Trajectory.from_angles(
        model, np.array([0.0]), np.array([phi]), np.zeros((1, 2)), np.zeros((1, 2))
    )
    theta = {"S": phi[0], "E": phi[1] - phi[0]}
    np.testing.assert_allclose(
        traj.point("S")[0][0], point_position(model, theta, Point("S1", (0, 0))), atol=1e-14
    )
    np.testing.assert_allclose(
        traj.point("S1_end")[0][0],
        point_position(model, theta, Point("S1", (0.311, 0))),
        atol=1e-14,
    )
    np.testing.assert_allclose(
        traj.point("S2_end")[0][0],
        point_position(model, theta, Point("S2", (0.295, 0))),
        atol=1e-14,
    )
    assert np.allclose(traj.theta[0], [phi[0], phi[1] - phi[0]])


def test_coordinates_and_support_inputs():
    model = upper()
    t = np.linspace(0, 1, 4)
    traj = Trajectory.from_angles(model, t, *analytic(model, t))
    q, qd, qdd = traj.coordinates("relative")
    assert np.allclose(q[:, 1], traj.phi[:, 1] - traj.phi[:, 0])
    assert traj.coordinates("natural")[0] is traj.x
    u = traj.support_inputs()
    assert u.shape == (4, 6)
    assert np.allclose(u[:, 4:], traj.r_S_dd)
    with pytest.raises(ValueError, match="coordinate set"):
        traj.coordinates("absolute")
    with pytest.raises(KeyError, match="natural points"):
        traj.point("W")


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
    np.testing.assert_allclose(a.x_dd, b.x_dd, atol=1e-14)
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
        assert traj.natural_point_names == natural_layout(model, ModelSymbols(model)).point_names
