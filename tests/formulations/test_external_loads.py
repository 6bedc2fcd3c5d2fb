"""Time-varying external loads in every coordinate set (issue 16): a force at a moving
point and a free moment on a body, known inputs of the kernels."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.dynamics import inverse_dynamics
from symbio.model import load_model, set_parameter
from symbio.motion import load_motion
from symbio.solve import solve_motion

SETS = ("absolute_angles", "joint_angles", "natural", "absolute", "matrix_r")


def _loaded(name: str):
    model = set_parameter(load_model(name), "external_loads",
                          {"push": {"body": "S2"}, "lean": {"body": "S1"}})
    traj = load_motion(model, "synthetic")
    t = traj.t
    wrist = traj.points([("S2", (0.295, 0.0))])[0]
    arm = traj.points([("S1", (0.15, 0.02))])[0]
    values = np.column_stack([
        5 + np.sin(t), -20 + 0 * t, wrist[:, 0], wrist[:, 1], 1.5 * np.cos(t),  # push
        -3 + 0 * t, 2 * t, arm[:, 0] + 0.01, arm[:, 1], 0.3 + 0 * t,          # lean
    ])
    return model, traj.with_loads(values), values


def test_inverse_dynamics_changes_by_the_loads_moments():
    """An identity, by hand: each load changes the torque of every joint between the
    support and its body by −((P − r_J) × F + M_z)."""
    model, traj, v = _loaded("upper_limb")
    plain = load_model("upper_limb")
    with_loads = inverse_dynamics(model, traj).tau
    without = inverse_dynamics(plain, load_motion(plain, "synthetic")).tau
    r_S = traj.points([("S1", (0.0, 0.0))])[0]
    r_E = traj.points([("S2", (0.0, 0.0))])[0]

    def moment(load: slice, about: np.ndarray) -> np.ndarray:
        fx, fy, px, py, mz = v[:, load].T
        return (px - about[:, 0]) * fy - (py - about[:, 1]) * fx + mz

    push, lean = slice(0, 5), slice(5, 10)
    expected_S = without[:, 0] - moment(push, r_S) - moment(lean, r_S)
    expected_E = without[:, 1] - moment(push, r_E)  # the lean acts on the arm only
    np.testing.assert_allclose(with_loads[:, 0], expected_S, rtol=0, atol=1e-10)
    np.testing.assert_allclose(with_loads[:, 1], expected_E, rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", ["upper_limb", "upper_limb_points"])
def test_every_coordinate_set_gives_the_same_forces_and_reactions(name):
    model, traj, _ = _loaded(name)
    sols = {c: solve_motion(model, traj, coords=c) for c in SETS}
    ref = sols["absolute_angles"]
    assert np.all(ref.status == "optimal")
    for c, s in sols.items():
        assert np.all(s.status == "optimal"), c
        np.testing.assert_allclose(s.force, ref.force, rtol=0, atol=1e-8, err_msg=c)
        for j in ref.reactions:
            np.testing.assert_allclose(s.reactions[j], ref.reactions[j], rtol=0, atol=1e-8,
                                       err_msg=f"{c} {j}")
    # the loads matter
    plain = solve_motion(load_model(name), "synthetic")
    assert np.max(np.abs(plain.force - ref.force)) > 10.0


def test_chunks_carry_the_loads():
    model, traj, _ = _loaded("upper_limb")
    whole = solve_motion(model, traj)
    parts = solve_motion(model, traj, chunk_frames=100)
    np.testing.assert_array_equal(parts.force, whole.force)
