"""``symbio id`` (symbio.dynamics): joint torques of a motion, OpenSim's layout."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from symbio.cli import main
from symbio.dynamics import inverse_dynamics
from symbio.model import load_model, set_parameter
from symbio.motion.formats.sto import read_sto_table
from symbio.solve import solve_motion


def test_joint_torques_are_what_the_solved_muscles_give():
    """An identity across coordinate sets: the forces solved in absolute angles, times
    the moment arms about each joint, give the joint-angle inverse dynamics."""
    from symbio.formulations import formulation
    from symbio.kernels import kernel_package
    from symbio.motion import load_motion

    model = load_model("upper_limb")
    traj = load_motion(model, "synthetic")
    res = inverse_dynamics(model, traj)
    sol = solve_motion(model, traj)
    fm = formulation("absolute_angles", model)
    kernels = kernel_package(model, (fm.name,)).load("auto")
    q, _, _ = fm.coordinates(traj)
    arms = fm.kernel(kernels, "moment_arms")(q, traj.support_inputs())  # (K, joints, m)
    torque = np.einsum("kjm,km->kj", arms, sol.force)
    order = [j.name for j in model.joints]
    for i, joint in enumerate(res.joints):
        np.testing.assert_allclose(res.tau[:, i], torque[:, order.index(joint)], rtol=0,
                                   atol=1e-8 * np.max(np.abs(res.tau)))
    assert np.max(np.abs(res.tau)) > 1.0


def test_coordinate_names_and_signs():
    """A joint whose motion files call its angle ``elbow_flexion`` with sign −1 gets a
    column of that name, its torque in that coordinate's sign."""
    base = load_model("upper_limb")
    renamed = set_parameter(base, "joints.E.coordinates", [{"name": "elbow_flexion",
                                                            "sign": -1}])
    a, b = inverse_dynamics(base, "synthetic"), inverse_dynamics(renamed, "synthetic")
    assert list(b.columns()) == ["S_moment", "elbow_flexion_moment"]
    np.testing.assert_array_equal(b.tau[:, 1], -a.tau[:, 1])
    np.testing.assert_array_equal(b.tau[:, 0], a.tau[:, 0])


def test_cli_writes_sto_and_csv(tmp_path, capsys):
    sto = tmp_path / "id.sto"
    assert main(["id", "upper_limb", "-o", str(sto)]) == 0
    assert "peak |E_moment|" in capsys.readouterr().out
    table = read_sto_table(sto)
    assert set(table.columns) >= {"S_moment", "E_moment"}
    out = tmp_path / "id.csv"
    assert main(["id", "upper_limb", "-o", str(out), "-q"]) == 0
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 360 and math.isclose(float(rows[0]["E_moment"]),
                                             float(table.columns["E_moment"][0]), rel_tol=1e-12)
    meta = json.loads((tmp_path / "id.csv.json").read_text())
    assert meta["columns"]["E_moment"]["unit"] == "N m"
    assert main(["id", "upper_limb", "-o", str(tmp_path / "id.txt")]) == 2
    assert main(["id", "upper_limb", "--motion", str(tmp_path / "none.mot")]) == 2
    assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("name", ["upper_limb_points"])
def test_bundled_models_run(name):
    res = inverse_dynamics(load_model(name), "synthetic")
    assert np.all(np.isfinite(res.tau))
