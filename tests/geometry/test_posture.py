"""Numeric kinematics: positions (seed 004 eq. 3), path lengths and moment arms.

The moment arm of a points path is −∂l/∂θ, checked against central finite differences
of the path length; an effective path's is its signed polynomial or constant."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symbio.geometry.frames import absolute_angles
from symbio.geometry.posture import (
    joint_position,
    moment_arm,
    path_length,
    point_position,
)
from symbio.model import Point, PointsPath, load_model, replace_path

UPPER_OI = "upper_limb_oi"  # bundled models (symbio/models/*.toml)
UPPER = "upper_limb"

OI = load_model(UPPER_OI)
UPPER_MODEL = load_model(UPPER)
H = 1e-6

angles = st.floats(min_value=-math.pi / 2, max_value=math.pi, allow_nan=False)


def fd_moment_arm(model, theta, path, joint, h=H):
    """−∂l/∂θ_joint by central differences."""
    plus = dict(theta, **{joint: theta[joint] + h})
    minus = dict(theta, **{joint: theta[joint] - h})
    return -(path_length(model, plus, path) - path_length(model, minus, path)) / (2 * h)


# --- positions -----------------------------------------------------------------------------
def test_positions_follow_eq3():
    m = UPPER_MODEL
    hanging = {"S": 0.0, "E": 0.0}
    assert joint_position(m, hanging, "S") == pytest.approx([0.0, 0.0])
    assert joint_position(m, hanging, "E") == pytest.approx([0.0, -0.311])
    # arm raised forward to horizontal (φ₁ = 90°): the elbow is at +x
    raised = {"S": math.pi / 2, "E": 0.0}
    assert joint_position(m, raised, "E") == pytest.approx([0.311, 0.0], abs=1e-15)
    # η points anterior (+x) when the segment hangs down
    assert point_position(m, hanging, Point("S1", (0.1, 0.02))) == pytest.approx([0.02, -0.1])
    # forearm flexed 90° at the elbow with the arm hanging: the hand points forward
    flexed = {"S": 0.0, "E": math.pi / 2}
    assert point_position(m, flexed, Point("S2", (0.2, 0.0))) == pytest.approx(
        [0.2, -0.311], abs=1e-15
    )
    # support points are in the support's non-rotating frame
    assert point_position(m, raised, Point("S0", (0.03, 0.02))) == pytest.approx([0.03, 0.02])


def test_absolute_angles_add_up():
    phi = absolute_angles(UPPER_MODEL, {"S": 0.3, "E": 0.5})
    assert phi == pytest.approx({"S0": 0.0, "S1": 0.3, "S2": 0.8})


def test_path_length_of_a_straight_line():
    p = OI.muscle("m6").path
    # full extension: both points on the limb axis; the olecranon tip (ξ = −25 mm on the
    # forearm) lies proximal to the elbow, 0.311 − 0.12 − 0.025 from the origin
    assert path_length(OI, {"S": 0.0, "E": 0.0}, p) == pytest.approx(0.166)
    # elbow at 90°: a right triangle with legs 0.191 (humerus) and 0.025 (olecranon)
    assert path_length(OI, {"S": 0.4, "E": math.pi / 2}, p) == pytest.approx(
        math.hypot(0.191, 0.025)
    )


# --- points paths: moment arm = −∂l/∂θ -----------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(s=angles, e=st.floats(min_value=-0.3, max_value=math.pi - 0.1))
def test_points_moment_arm_is_minus_dl_dtheta(s, e):
    theta = {"S": s, "E": e}
    for name, joints in (("m5", ("S", "E")), ("m6", ("S", "E"))):
        muscle = OI.muscle(name)
        for joint in joints:
            exact = moment_arm(OI, theta, muscle, joint)
            assert exact == pytest.approx(fd_moment_arm(OI, theta, muscle.path, joint), abs=1e-7), (
                name,
                joint,
                theta,
            )


def test_m6_does_not_act_at_the_shoulder():
    rng = np.random.default_rng(0)
    for s, e in rng.uniform(-1.0, 2.5, size=(20, 2)):
        theta = {"S": s, "E": e}
        assert moment_arm(OI, theta, OI.muscle("m6"), "S") == pytest.approx(0.0, abs=1e-15)
        assert fd_moment_arm(OI, theta, OI.muscle("m6").path, "S") == pytest.approx(0, abs=1e-9)


def test_points_moment_arm_with_via_points_on_three_bodies():
    path = {
        "type": "points",
        "origin": {"body": "S0", "at": [0.02, 0.01]},
        "via": [
            {"body": "S1", "at": [0.15, 0.03]},
            {"body": "S1", "at": [0.30, 0.025]},
            {"body": "S2", "at": [0.02, 0.02]},
        ],
        "insertion": {"body": "S2", "at": [0.2, 0.01]},
    }
    m = replace_path(OI, "m1", path)
    muscle = m.muscle("m1")
    assert isinstance(muscle.path, PointsPath) and m.crossed_joints(muscle) == ["S", "E"]
    rng = np.random.default_rng(4)
    for s, e in rng.uniform(-0.5, 2.5, size=(25, 2)):
        theta = {"S": s, "E": e}
        for joint in ("S", "E"):
            assert moment_arm(m, theta, muscle, joint) == pytest.approx(
                fd_moment_arm(m, theta, muscle.path, joint), abs=1e-7
            )


def test_oi_moment_arms_vanish_at_full_extension():
    """seed 004 Fig. 2b: at full extension (α = 180°, arm hanging) the straight triceps
    have no moment arm about the elbow, so they cannot decelerate flexion there."""
    straight = {"S": 0.0, "E": 0.0}
    for name in ("m5", "m6"):
        muscle = OI.muscle(name)
        assert moment_arm(OI, straight, muscle, "E") == pytest.approx(0.0, abs=1e-12)
        assert fd_moment_arm(OI, straight, muscle.path, "E") == pytest.approx(0.0, abs=1e-9)
    # m6 loses its elbow moment arm whatever the shoulder does
    for s in (-0.5, 0.7, 2.0):
        assert moment_arm(OI, {"S": s, "E": 0.0}, OI.muscle("m6"), "E") == pytest.approx(
            0.0, abs=1e-12
        )


def test_oi_triceps_are_extensors_when_flexed():
    for e in (0.3, math.pi / 2, 2.2):
        for s in (0.0, 0.5):
            theta = {"S": s, "E": e}
            assert moment_arm(OI, theta, OI.muscle("m6"), "E") < 0
            assert moment_arm(OI, theta, OI.muscle("m5"), "E") < 0
    # an origin–insertion moment arm is bounded by the distance of the olecranon tip
    for e in np.linspace(0.0, math.pi - 0.1, 30):
        r = moment_arm(OI, {"S": 0.0, "E": e}, OI.muscle("m6"), "E")
        assert -0.025 - 1e-12 <= r <= 0.0 + 1e-12


# --- effective paths -----------------------------------------------------------------------
# seed 004 Table 1 (mm, α in degrees), and the signs of the actions
TABLE1 = {
    "m1": ((5.864e-05, -2.500e-02, 2.831e00, -2.760e01), +1),
    "m4": ((4.321e-05, -1.976e-02, 2.587e00, -5.740e01), +1),
    "m6": ((-6.173e-06, 2.698e-03, -2.754e-01, 2.920e01), -1),
}


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_effective_moment_arm_is_the_signed_polynomial(name):
    (a, b, c, d), sign = TABLE1[name]
    muscle = UPPER_MODEL.muscle(name)
    for theta_e_deg in (0.0, 20.0, 45.0, 90.0, 135.0):
        alpha = 180.0 - theta_e_deg
        expected = sign * (a * alpha**3 + b * alpha**2 + c * alpha + d) * 1e-3
        theta = {"S": 0.4, "E": math.radians(theta_e_deg)}
        assert moment_arm(UPPER_MODEL, theta, muscle, "E") == pytest.approx(
            expected, rel=1e-9, abs=1e-12
        )


def test_effective_constant_shoulder_arms():
    for name, sign in (("m4", 1), ("m5", -1), ("m7", -1), ("m8", 1)):
        muscle = UPPER_MODEL.muscle(name)
        for s in (-0.3, 0.0, 1.2):
            r = moment_arm(UPPER_MODEL, {"S": s, "E": 1.0}, muscle, "S")
            assert r == pytest.approx(sign * 0.025, rel=1e-12)


def test_effective_moment_arm_depends_only_on_its_joint():
    m4 = UPPER_MODEL.muscle("m4")
    r = [moment_arm(UPPER_MODEL, {"S": s, "E": 1.1}, m4, "E") for s in (-0.5, 0.0, 1.5)]
    assert r[0] == r[1] == r[2]
