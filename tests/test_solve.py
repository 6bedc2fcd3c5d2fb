"""symbio solve end to end (seed 004 §§5–6, issue Show list): joint and natural coordinates
give the same forces and reactions; solutions satisfy the KKT conditions; origin–insertion
paths make frames infeasible where the extensors' moment arms vanish; results files read
back. The motion is the SYNTHETIC stand-in task."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import Trajectory, load_motion
from symbio.optimize import Cost, check_kkt
from symbio.solve import solve_motion

MODEL = load_model("upper_limb")
TRAJ = load_motion(MODEL, "synthetic")


@pytest.mark.parametrize("p", [1, 2, 3])
def test_joint_and_natural_coordinates_agree(p):
    q = solve_motion(MODEL, TRAJ, cost="stress", p=p, coords="joint")
    x = solve_motion(MODEL, TRAJ, cost="stress", p=p, coords="natural")
    assert (q.status == "optimal").all() and (x.status == "optimal").all()
    fmax = np.array([m.force_max for m in MODEL.muscles])
    dF = np.abs(q.force - x.force).max(axis=0)
    print(f"p={p}: max |F_q - F_x| / F_max per muscle: {np.round(dF / fmax, 12)}")
    assert (dF < 1e-6 * fmax).all()
    for j in q.reactions:
        scale = np.abs(q.reactions[j]).max()
        dR = np.abs(q.reactions[j] - x.reactions[j]).max()
        print(f"p={p}: reaction {j}: max difference {dR:.2e} N of {scale:.1f} N")
        assert dR < 1e-6 * scale


@pytest.mark.parametrize(
    "cost,p",
    [("stress", 2), ("stress", 3), ("force", 2), ("power", 2), ("relative", 2), ("stress", 1)],
)
def test_returned_solutions_satisfy_kkt(cost, p):
    res = solve_motion(MODEL, TRAJ, cost=cost, p=p, coords="joint")
    rep = check_kkt(res.problem, Cost(cost, p), res.solution, tol=1e-6)
    ok = res.status == "optimal"
    assert ok.any()
    assert bool(np.all(rep.ok[ok])), np.nanmax(rep.max_violation[ok])


def _quick_flicks(model, frames=121):
    """Arm hanging, the elbow flicking near full extension, θ_E = 5° − 3° cos(2πt/0.3 s):
    at each 8° turning point the forearm decelerates with about 23 rad/s², which needs an
    extension torque — exactly where origin–insertion triceps have almost no lever."""
    t = np.linspace(0.0, 1.2, frames)
    w = 2 * np.pi / 0.3
    a = np.radians(3.0)
    th_e = np.radians(5.0) - a * np.cos(w * t)
    phi = np.column_stack([0 * t, th_e])
    phid = np.column_stack([0 * t, a * w * np.sin(w * t)])
    phidd = np.column_stack([0 * t, a * w**2 * np.cos(w * t)])
    return Trajectory.from_angles(
        model, t, phi, phid, phidd, synthetic=True, source="test: elbow flicks near full extension"
    )


def test_origin_insertion_paths_give_flagged_infeasible_frames():
    eff = load_model("upper_limb")
    oi = load_model("upper_limb_oi")
    a = solve_motion(eff, _quick_flicks(eff), cost="stress", p=2)
    b = solve_motion(oi, _quick_flicks(oi), cost="stress", p=2)
    assert (a.status == "optimal").all()
    bad = b.status == "infeasible"
    print(f"origin-insertion m5, m6: {bad.sum()} of {len(bad)} frames infeasible")
    assert bad.any()
    # the infeasible frames are those that need elbow extension: near the 8° turning points
    th_e = _quick_flicks(oi).theta[:, 1]
    assert np.degrees(th_e[bad]).min() > 6.0
    assert np.isnan(b.force[bad]).all() and np.isnan(b.reactions["E"][bad]).all()
    assert (b.residual[bad] > 1e-6).all()  # the residual says how far from feasible


def test_cli_solve_writes_csv_and_sto(tmp_path):
    from symbio.motion import read_sto_table

    out = tmp_path / "r.csv"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "symbio.cli",
            "solve",
            "upper_limb",
            "--motion",
            "synthetic",
            "--cost",
            "stress",
            "--p",
            "2",
            "-o",
            str(out),
            "-q",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    assert "SYNTHETIC" in done.stdout
    import csv

    rows = list(csv.DictReader(line for line in out.open() if not line.startswith("#")))
    assert len(rows) == 360 and {"F_m4", "R_E_x", "status"} <= set(rows[0])
    assert all(r["status"] == "optimal" for r in rows)
    assert float(rows[100]["F_m4"]) == pytest.approx(
        float(rows[100]["sigma_m4"]) * MODEL.muscle("m4").pcsa
    )
    assert "SYNTHETIC" in out.read_text().splitlines()[2]
    sto = tmp_path / "r.sto"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "symbio.cli",
            "solve",
            "upper_limb",
            "-o",
            str(sto),
            "-q",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    table = read_sto_table(sto)
    assert table.meta["synthetic"] == "yes" and table.meta["inDegrees"] == "no"
    cols = table.columns
    assert len(cols["F_m4"]) == 360 and np.all(cols["status"] == 0)


def test_command_line_costs_are_the_solver_costs():
    """The command line spells the costs without importing the solver: the same list."""
    from symbio.cli import SOLVE_COSTS
    from symbio.solve import COSTS, cost_method

    assert SOLVE_COSTS == COSTS
    for name in COSTS:
        assert cost_method(name) is not None
