"""Physiological solves of whole motions (issue 15): ``solve_motion(muscles=...)`` and
``symbio solve --muscle-model``, on the bundled upper_limb_hill."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import ModelError, load_model, set_parameter
from symbio.solve import MUSCLE_MODEL_NAMES, SolveError, activation_map, solve_motion


@pytest.fixture(scope="module")
def hill():
    return load_model("upper_limb_hill")


def _f0(model) -> np.ndarray:
    return np.array([mu.physiology.max_isometric_force if mu.physiology else mu.force_max
                     for mu in model.muscles])


@pytest.fixture(scope="module")
def phys2(hill):
    return solve_motion(hill, "synthetic", muscles="phys2")


@pytest.mark.parametrize("p", [2, 3])
def test_joint_and_natural_coordinates_agree_with_physiology(hill, phys2, p):
    """§6.1 of seed 004 with Hill-type units: the joint and natural forms give the same
    forces (issue: to 1e-6 × F₀; measured 5e-15 for p = 2, 1.3e-8 for p = 3)."""
    joint = phys2 if p == 2 else solve_motion(hill, "synthetic", p=p, muscles="phys2")
    natural = solve_motion(hill, "synthetic", p=p, coords="natural", muscles="phys2")
    assert np.all(joint.status == "optimal") and np.all(natural.status == "optimal")
    err = np.abs(natural.force - joint.force) / _f0(hill)
    assert np.max(err) < 1e-6, np.max(err)


def test_phys2_forces_balance_the_equations_and_follow_the_units(hill, phys2):
    assert phys2.muscle_model == "phys2" and np.all(phys2.status == "optimal")
    a = phys2.activation()
    assert a.shape == phys2.force.shape and np.all(a >= -1e-12) and np.all(a <= 1 + 1e-12)
    # F = g a + p on every frame, from the kernels' lengths and velocities
    traj_amap, _ = activation_map(hill, "absolute_angles", *_kernels_and_traj(hill))
    np.testing.assert_allclose(phys2.force, traj_amap.forces(a), rtol=1e-12, atol=1e-9)
    # σ is F/A, and those stresses satisfy the (ideal) equations of motion
    pcsa = np.array([mu.pcsa for mu in hill.muscles])
    np.testing.assert_allclose(phys2.sigma * pcsa, phys2.force, rtol=1e-12)
    res = phys2.problem.residual(phys2.sigma)
    assert np.max(np.abs(res)) < 1e-8 * np.max(np.abs(phys2.problem.rhs))
    # the physiology matters: the forces differ from the ideal solve of the same model
    ideal = solve_motion(hill, "synthetic")
    assert np.max(np.abs(ideal.force - phys2.force)) > 1.0


def _kernels_and_traj(model):
    from symbio.kernels import kernel_package
    from symbio.motion import load_motion

    kernels = kernel_package(model, ("absolute_angles",)).load("auto")
    return kernels, load_motion(model, "synthetic")


def test_the_ideal_default_reproduces_the_upper_limb_exactly(hill):
    ours = solve_motion(hill, "synthetic")
    theirs = solve_motion(load_model("upper_limb"), "synthetic")
    assert ours.muscle_model == "ideal" and ours.activations is None
    assert np.array_equal(ours.force, theirs.force)


def test_chunks_give_the_one_piece_answer(hill, phys2):
    parts = solve_motion(hill, "synthetic", muscles="phys2", chunk_frames=100)
    assert np.array_equal(parts.force, phys2.force)
    assert np.array_equal(parts.activation(), phys2.activation())


def test_phys3_keeps_each_frame_within_reach_of_the_one_before(hill, phys2):
    from symbio.optimize.physiology import activation_bounds

    p3 = solve_motion(hill, "synthetic", muscles="phys3", chunk_frames=100)
    assert p3.muscle_model == "phys3" and np.all(p3.status == "optimal")
    a = p3.activation()
    units = [mu.physiology for mu in hill.muscles]
    for j, u in enumerate(units):
        if u is None:
            continue
        lo, hi = activation_bounds(a[:-1, j], np.diff(p3.time), u.activation_time,
                                   u.deactivation_time, u.min_activation)
        assert np.all(a[1:, j] >= lo - 1e-9) and np.all(a[1:, j] <= hi + 1e-9)
    # the first frame has no frame before: Phys. 2's answer
    np.testing.assert_allclose(a[0], phys2.activation()[0], atol=1e-9)


def test_physiology_needs_units_and_fibres(hill):
    with pytest.raises(SolveError, match="physiology"):
        solve_motion(load_model("upper_limb"), "synthetic", muscles="phys2")
    with pytest.raises(SolveError, match="muscle model must be one of"):
        solve_motion(hill, "synthetic", muscles="phys9")
    with pytest.raises(SolveError, match="pseudoinverse"):
        solve_motion(hill, "synthetic", cost="pseudoinverse", muscles="phys2")
    long_tendon = set_parameter(hill, "muscles.m3.physiology.tendon_slack_length", "1 m")
    with pytest.raises(ModelError, match=r"muscles\.m3\.physiology\.tendon_slack_length.*"
                                         r"m3.* at E = "):
        solve_motion(long_tendon, "synthetic", muscles="phys2")
    assert MUSCLE_MODEL_NAMES == ("ideal", "phys2", "phys3")


def test_cli_writes_activations(tmp_path, capsys):
    out = tmp_path / "hill.csv"
    assert main(["solve", "upper_limb_hill", "--muscle-model", "phys2", "-q",
                 "-o", str(out)]) == 0
    assert "muscles phys2" in capsys.readouterr().out
    with open(out, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 360 and "a_m1" in rows[0] and "F_m1" in rows[0]
    meta = json.loads(out.with_name(out.name + ".json").read_text())
    assert meta["muscle_model"] == "phys2"
    assert meta["columns"]["a_m1"]["unit"] == ""
    sto = tmp_path / "hill.sto"
    assert main(["solve", "upper_limb_hill", "--muscle-model", "phys2", "-q",
                 "-o", str(sto)]) == 0
    act = (tmp_path / "hill_activation.sto").read_text().splitlines()
    header = act.index("endheader")
    first = dict(zip(act[header + 1].split("\t"), act[header + 2].split("\t"), strict=True))
    assert float(first["m1"]) == pytest.approx(float(rows[0]["a_m1"]), abs=1e-12)


def test_cli_refuses_physiology_without_units(capsys):
    assert main(["solve", "upper_limb", "--muscle-model", "phys2", "-q"]) == 2
    err = capsys.readouterr().err
    assert "physiology" in err and "Traceback" not in err


@pytest.mark.parametrize("options, words", [
    ({"reserve": 1.0}, "reserve"),
    ({"cost": "relative"}, "relative"),
    ({"cost": "minmax"}, "minmax"),
])
def test_phys3_refuses_what_takes_a_scale_from_the_whole_motion(hill, options, words):
    with pytest.raises(SolveError, match=f"phys3 cannot take.*{words}"):
        solve_motion(hill, "synthetic", muscles="phys3", **options)
    # Phys. 2 takes them
    assert np.all(solve_motion(hill, "synthetic", muscles="phys2", **options).status
                  == "optimal")
