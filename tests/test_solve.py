"""symbio solve end to end (seed 004 §§5–6, issue Show list): joint and natural coordinates
give the same forces and reactions; solutions satisfy the KKT conditions; origin–insertion
paths make frames infeasible where the extensors' moment arms vanish; results files read
back. The motion is the SYNTHETIC stand-in task."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from symbio.model import content_hash, load_model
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


def _cli(*args):
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", *args], capture_output=True, text=True
    )
    return done


def test_cli_solve_writes_a_plain_csv_with_a_json_sidecar(tmp_path):
    """A bare pandas.read_csv reads the CSV (one header row, LF line ends, empty cells for
    frames without a solution); the metadata and every column's unit are in <file>.json."""
    pd = pytest.importorskip("pandas")
    out = tmp_path / "r.csv"
    done = _cli("solve", "upper_limb", "--motion", "synthetic", "--reserve", "100",
                "-o", str(out), "-q")
    assert done.returncode == 0, done.stderr
    assert "SYNTHETIC" in done.stdout and "r.csv.json" in done.stdout
    raw = out.read_bytes()
    assert b"\r" not in raw and not raw.startswith(b"#")
    frame = pd.read_csv(out)
    assert frame.shape[0] == 360 and (frame["status"] == "optimal").all()
    assert list(frame.columns[:4]) == ["time", "status", "theta_S", "theta_E"]
    assert {"F_m4", "R_E_x", "reserve_phi_S1", "reserve_phi_S2", "residual"} <= set(frame)
    assert frame["F_m4"][100] == pytest.approx(frame["sigma_m4"][100] * MODEL.muscle("m4").pcsa)
    # the angles are the motion's: the synthetic flexion task starts at θ_E = 10°
    assert np.degrees(frame["theta_E"][0]) == pytest.approx(10.0, abs=1e-9)
    meta = json.loads((tmp_path / "r.csv.json").read_text(encoding="utf-8"))
    assert meta["data_file"] == "r.csv" and meta["synthetic"] is True
    assert meta["model"] == "upper_limb" and meta["model_hash"] == content_hash(MODEL)
    assert (meta["cost"], meta["p"], meta["coordinates"]) == ("stress", 2.0, "absolute_angles")
    assert set(meta["columns"]) == set(frame.columns)
    units = {n: c["unit"] for n, c in meta["columns"].items()}
    assert (units["time"], units["theta_E"], units["sigma_m1"], units["F_m1"]) == (
        "s", "rad", "Pa", "N")
    assert units["reserve_phi_S1"] == "N m" and units["R_E_y"] == "N"
    assert meta["status"] == {"optimal": 360, "infeasible": 0, "failed": 0}
    assert any("smoothed" in n for n in meta["motion"]["notes"])


def test_frames_without_a_solution_are_empty_cells(tmp_path):
    pd = pytest.importorskip("pandas")
    from symbio.solve import solve_motion

    res = solve_motion(load_model("upper_limb_oi"), "synthetic", task="overhead")
    bad = res.status != "optimal"
    assert bad.any()
    res.save(tmp_path / "r.csv")
    frame = pd.read_csv(tmp_path / "r.csv")
    assert frame["F_m6"][bad].isna().all() and frame["F_m6"][~bad].notna().all()
    assert (frame["status"][bad] == "infeasible").all()
    meta = json.loads((tmp_path / "r.csv.json").read_text(encoding="utf-8"))
    assert meta["frames_without_solution"] == np.flatnonzero(bad).tolist()


def test_cli_solve_writes_opensim_static_optimization_files(tmp_path):
    """-o X.sto: OpenSim's StaticOptimization layout — actuator forces in X.sto (muscles by
    name, then reserves), activations F/F_max in X_activation.sto."""
    from symbio.motion import read_sto_table

    sto = tmp_path / "r.sto"
    done = _cli("solve", "upper_limb", "--reserve", "100", "-o", str(sto), "-q")
    assert done.returncode == 0, done.stderr
    forces = read_sto_table(sto)
    acts = read_sto_table(tmp_path / "r_activation.sto")
    assert forces.meta["synthetic"] == "yes" and forces.meta["inDegrees"] == "no"
    names = [m.name for m in MODEL.muscles]
    assert list(forces.columns) == [*names, "reserve_phi_S1", "reserve_phi_S2"]
    assert list(acts.columns) == names
    assert sto.read_text(encoding="utf-8").splitlines()[0] == "Static Optimization"
    for m in MODEL.muscles:
        np.testing.assert_allclose(acts.columns[m.name] * m.force_max, forces.columns[m.name],
                                   rtol=1e-12)
    assert (acts.columns["m5"] >= MODEL.muscle("m5").stress_min / MODEL.muscle("m5").stress_max
            - 1e-12).all()
    meta = json.loads((tmp_path / "r.sto.json").read_text(encoding="utf-8"))
    assert meta["activation_file"] == "r_activation.sto" and meta["data_format"] == "sto"


@pytest.mark.parametrize("name", ["r.xlsx", "r.mot", "r", "r.json"])
def test_an_unknown_results_extension_is_an_error(tmp_path, name):
    done = _cli("solve", "upper_limb", "-o", str(tmp_path / name), "-q")
    assert done.returncode == 2 and "results are written as .csv" in done.stderr
    assert "Traceback" not in done.stderr and not list(tmp_path.iterdir())


def test_a_solution_prints_as_its_summary():
    from symbio.solve import solve_motion

    res = solve_motion(MODEL, "synthetic")
    text = repr(res)
    assert len(text) < 1000 and "optimal 360" in text and "peak forces" in text


def test_to_dataframe_holds_the_columns_and_the_metadata():
    pytest.importorskip("pandas")
    from symbio.solve import solve_motion

    res = solve_motion(MODEL, "synthetic")
    frame = res.to_dataframe()
    assert list(frame.columns) == ["time", "status", *res.columns()]
    np.testing.assert_array_equal(frame["F_m3"].to_numpy(), res.force[:, 2])
    assert frame.attrs["model_hash"] == content_hash(MODEL)


def test_command_line_costs_are_the_solver_costs():
    """The command line spells the costs without importing the solver: the same list."""
    from symbio.cli import SOLVE_COSTS
    from symbio.solve import COSTS, cost_method

    assert SOLVE_COSTS == COSTS
    for name in COSTS:
        assert cost_method(name) is not None


@pytest.mark.parametrize(("cost", "stated"), [("minmax", False), ("pseudoinverse", False),
                                              ("stress", True)])
def test_only_a_cost_with_a_power_states_p(tmp_path, cost, stated):
    """Min–max and the pseudoinverse have no p: their summary, .sto header and sidecar
    say none (they said "p = 2", the command line's default)."""
    from symbio.motion import read_sto_table
    from symbio.solve import solve_motion

    res = solve_motion(MODEL, "synthetic", cost=cost, p=3.0 if stated else 2.0)
    first = res.summary().splitlines()[0]
    assert ("(p = 3)" in first) is stated and ("p =" in first) is stated
    res.save(tmp_path / "r.sto")
    notes = read_sto_table(tmp_path / "r.sto").meta
    header = (tmp_path / "r.sto").read_text(encoding="utf-8").split("endheader")[0]
    assert (", p 3," in header) is stated and ("p 2" not in header), (notes, header)
    meta = json.loads((tmp_path / "r.sto.json").read_text(encoding="utf-8"))
    assert meta["p"] == (3.0 if stated else None)


def test_the_run_tally_counts_and_peaks_over_the_optimal_frames():
    """RunTally (what a chunked run's summary says) against plain NumPy over the whole
    solution: statuses counted, peaks over the optimal frames only, two chunks = one."""
    from collections import Counter
    from dataclasses import replace

    from symbio.solve import RunTally, solve_motion

    res = solve_motion(MODEL, "synthetic", reserve=100.0)
    status = np.asarray(res.status).astype("<U10")
    status[[3, 50, 51]] = "infeasible"
    status[200] = "failed"
    force, reserve = res.force.copy(), res.reserve.copy()
    reactions = {j: r.copy() for j, r in res.reactions.items()}
    for x in (force, reserve, *reactions.values()):
        x[50] = 1e9  # a frame without a solution does not count in the peaks
    res = replace(res, status=status, force=force, reserve=reserve, reactions=reactions)
    ok = status == "optimal"
    # two chunks with frames out, one without (300: every frame optimal)
    parts = [replace(res, **{k: getattr(res, k)[s] for k in (
        "time", "status", "force", "sigma", "residual", "reserve", "theta")},
        reactions={j: r[s] for j, r in res.reactions.items()})
        for s in (slice(None, 100), slice(100, 300), slice(300, None))]
    assert (parts[2].status == "optimal").all()
    for tally in (RunTally.of(res), RunTally()):
        if not tally.frames:
            for part in parts:
                tally.add(part)
        assert tally.counts == {"optimal": int(ok.sum()), **{
            k: v for k, v in Counter(status.tolist()).items() if k != "optimal"}, "failed": 1}
        assert tally.without_solution == [3, 50, 51, 200] and tally.frames == len(status)
        np.testing.assert_array_equal(tally.peak_force, np.max(force[ok], axis=0))
        np.testing.assert_array_equal(tally.peak_reserve, np.max(np.abs(res.reserve[ok]), axis=0))
        for j, r in res.reactions.items():
            assert tally.peak_reaction[j] == pytest.approx(
                np.max(np.hypot(r[ok, 0], r[ok, 1])), rel=1e-15)
