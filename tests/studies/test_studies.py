"""The four comparisons of seed 004 §6 on the synthetic tasks: each study's numbers against
something independent (an identity of the mechanics, a hand computation from the model
file, a second algorithm), the verdicts on both sides of every criterion's threshold, and
the report."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import load_model, split_muscle
from symbio.motion import (
    MarkerData,
    MeasuredTrajectory,
    SmoothedMarkers,
    Smoothing,
    load_motion,
    synthetic_task,
    trajectory_from_data,
)
from symbio.solve import solve_motion
from symbio.studies import (
    CoordinatesStudy,
    CostsStudy,
    DecompositionStudy,
    PathsStudy,
    write_report,
)
from symbio.studies.criteria import (
    Above,
    AllOf,
    And,
    Below,
    Criterion,
    NonZero,
    Tiered,
    Zero,
    threshold,
)
from symbio.studies.measures import active_mask, f_max, moment_arms

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "symbio" / "models" / "upper_limb.toml"
MODEL_OI = ROOT / "symbio" / "models" / "upper_limb_oi.toml"


@pytest.fixture(scope="module")
def model():
    return load_model(MODEL)


@pytest.fixture(scope="module")
def oi():
    return load_model(MODEL_OI)


@pytest.fixture(scope="module")
def traj(model):
    return load_motion(model, "synthetic")  # the first task: flexion


@pytest.fixture(scope="module")
def overhead(model):
    return load_motion(model, "synthetic", task="overhead")


@pytest.fixture(scope="module")
def coords_result(model, traj):
    return CoordinatesStudy(markers=synthetic_task(model)).run(model, traj)


@pytest.fixture(scope="module")
def costs_result(model, traj):
    return CostsStudy(P=3).run(model, traj)


@pytest.fixture(scope="module")
def paths_overhead(model, oi, overhead):
    return PathsStudy(oi).run(model, overhead)


@pytest.fixture(scope="module")
def paths_flexion(model, oi, traj):
    return PathsStudy(oi).run(model, traj)


@pytest.fixture(scope="module")
def decomposition_result(model, traj):
    return DecompositionStudy("m4", 2, "divide").run(model, traj)


# -------------------------------------------------------------------------- §6.1 coordinates
def test_joint_and_natural_coordinates_give_the_same_forces(model, coords_result):
    fr = coords_result.frames
    fmax = f_max(model)
    for i, m in enumerate(x.name for x in model.muscles):
        d = np.abs(fr[f"F_{m}_q"] - fr[f"F_{m}_x"])
        assert np.all(np.isfinite(d))
        assert d.max() <= 1e-6 * fmax[i], m
    for j in ("S", "E"):
        for axis in "xy":
            d = np.abs(fr[f"R_{j}_{axis}_q"] - fr[f"R_{j}_{axis}_x"])
            assert d.max() <= 1e-6 * float(np.max(fmax))


def test_measured_points_that_are_exact_reproduce_the_exact_forces(model, traj):
    """The two-code machinery, checked by an identity: markers that move exactly as the
    trajectory's points give the natural formulation the same x, ẋ, ẍ as the angles do,
    hence the same forces (to rounding)."""
    pts = [(m.body, m.at) for m in model.markers]
    pos, vel, acc = traj.points(pts)
    cut = {m.name: slice(2 * i, 2 * i + 2) for i, m in enumerate(model.markers)}
    exact = SmoothedMarkers(
        traj.t, {n: pos[:, c] for n, c in cut.items()}, {n: vel[:, c] for n, c in cut.items()},
        {n: acc[:, c] for n, c in cut.items()},
    )
    a = solve_motion(model, traj, coords="natural")
    b = solve_motion(model, MeasuredTrajectory.of(traj, exact), coords="natural")
    assert np.max(np.abs(a.force - b.force)) < 1e-6


def test_two_codes_measure_a_stretched_segment(model, traj):
    """A marker moved 2 mm along the forearm on every frame: the forearm's length seen by the
    natural code is 2 mm longer, which the study reports as the length change (by hand:
    0.002 m), while the angles (from the least-squares fit) are unchanged."""
    pts = {m.name: traj.points([(m.body, m.at)])[0] for m in model.markers}
    d = pts["W"] - pts["E"]
    pts["W"] = pts["W"] + 0.002 * d / np.linalg.norm(d, axis=1, keepdims=True)
    markers = MarkerData(traj.t, pts, synthetic=True)
    res = CoordinatesStudy(markers=markers, smoothing=Smoothing(output="samples")).run(model, traj)
    assert res.values["paper_length"] == pytest.approx(0.002, rel=1e-3)
    assert res.values["paper_frames"] == len(traj)


def test_two_codes_differ_by_the_smoothing_only(model, coords_result):
    v = coords_result.values
    # positive (the codes smooth different coordinates) and below the practical threshold
    assert 0 < v["paper_dF_over_F_max"] < threshold("practically_equal")
    assert v["paper_dacc"] > 0 and v["paper_length"] < 1e-5


# ------------------------------------------------------------------------------- §6.2 paths
def _hand_extensor_capacity(model, arms, joint="E"):
    """Σ_j min(r_j A_j σ_min, r_j A_j σ_max): the most extensor torque (negative) the
    muscles give about ``joint`` within their bounds, from the moment arms alone."""
    k = [j.name for j in model.joints].index(joint)
    A = np.array([m.pcsa for m in model.muscles])
    lo = np.array([m.stress_min for m in model.muscles])
    hi = np.array([m.stress_max for m in model.muscles])
    r = arms[:, k, :]
    return np.minimum(r * A * lo, r * A * hi).sum(axis=1)


def test_overhead_task_tests_and_supports_both_path_claims(model, oi, overhead, paths_overhead):
    res = paths_overhead
    sensitive = next(c for c in res.conclusions if c.key == "sensitive")
    infeasible = next(c for c in res.conclusions if c.key == "infeasible")
    assert sensitive.verdict == "supported" and infeasible.verdict == "supported"
    # the frames without a solution are those whose elbow extensor demand exceeds, by a
    # hand computation from the origin–insertion moment arms, what the muscles can give
    fr = res.frames
    bad = fr["status_oi"] != "optimal"
    demand = fr["demand_E"]
    capacity = _hand_extensor_capacity(model, moment_arms(oi, overhead))
    beyond = demand < capacity - 1e-9
    assert beyond.sum() > 0
    assert np.all(bad[beyond])  # beyond the capacity: no solution can exist
    assert res.values["infeasible_oi"] == bad.sum() >= beyond.sum()
    np.testing.assert_allclose(fr["capacity_extensor_E_oi"], capacity, rtol=1e-12, atol=1e-12)
    # with the model's paths every frame solves, and the demand is within their capacity
    assert np.all(fr["status_effective"] == "optimal")
    assert np.all(demand >= _hand_extensor_capacity(model, moment_arms(model, overhead)))
    assert res.values["max_dF_over_F_max"] > 0.5  # the triceps' forces change by most of F_max


def test_flexion_task_cannot_test_the_path_claims(paths_flexion):
    """On the flexion task the elbow torque is a flexor torque on every frame (+2 to +13
    N·m), so the triceps' path never matters: both §6.2 claims are 'not tested', with the
    computed reason."""
    res = paths_flexion
    assert np.all(res.frames["demand_E"] > 0) and np.all(res.frames["demand_S"] > 0)
    for key in ("sensitive", "infeasible"):
        c = next(c for c in res.conclusions if c.key == key)
        assert c.verdict.startswith("not tested on this task"), c.verdict
        assert "E extensor torque needed on 0 of 360 frames" in c.verdict


# ---------------------------------------------------------------------- §6.3 decomposition
@pytest.mark.parametrize("into", [2, 3])
def test_split_muscle_sum_is_below_the_original_for_p2(model, traj, into):
    """p = 2 with PCSA divided: k equal sub-stresses cost k·σ'² instead of σ², so the
    optimum moves force away from the split muscle wherever it is active."""
    res = DecompositionStudy("m4", into, "divide").run(model, traj)
    fr = res.frames
    orig, total = fr["F_m4_original"], fr["F_m4_sum_of_subs"]
    s0 = solve_motion(model, traj, cost="stress", p=2)
    active = active_mask(model, s0, margin=1e-3)[:, [m.name for m in model.muscles].index("m4")]
    assert active.sum() > 0
    assert np.all(total[active] < orig[active])
    subs = [c for c in fr if c.startswith("F_m4") and c[4:5].isalpha() and len(c) == 5]
    assert len(subs) == into
    for c in subs:  # identical sub-muscles share the force equally
        np.testing.assert_allclose(fr[c], total / into, rtol=1e-6, atol=1e-6)


def test_volume_cost_keeps_the_split_muscles_force(model, traj, decomposition_result):
    fr = decomposition_result.frames
    orig, total = fr["F_m4_original_volume_cost"], fr["F_m4_sum_of_subs_volume_cost"]
    np.testing.assert_allclose(total, orig, rtol=1e-8, atol=1e-8)
    assert next(c for c in decomposition_result.conclusions if c.key == "volume").verdict == (
        "supported"
    )


def test_similar_role_is_read_from_the_model(decomposition_result):
    """m4 (biceps) flexes S and E. Crossing only those joints with its action there: the
    elbow flexors m1, m2, m3 and the shoulder flexors m8 — from Table 1 and §2 of the
    paper, as the model file declares them; not the extensors m5, m6, m7."""
    c = next(c for c in decomposition_result.conclusions if c.key == "similar_role")
    assert "m1, m2, m3, m8" in c.evidence
    assert decomposition_result.values["similar_muscles"] == 4
    assert c.verdict == "supported"


def test_similar_role_is_not_tested_when_the_split_adds_strength(model, traj):
    res = DecompositionStudy("m4", 2, "copy").run(model, traj)
    for key in ("similar_role", "volume"):
        c = next(c for c in res.conclusions if c.key == key)
        assert c.verdict.startswith("not tested on this task"), (key, c.verdict)


def test_split_muscle_model_solves_the_same_motion(model, traj):
    split = split_muscle(model, "m4", 2)
    sol = solve_motion(split, traj)
    assert (sol.status == "optimal").all()
    assert np.nanmax(sol.residual) < 1e-6


# ------------------------------------------------------------------------------ §6.4 costs
def test_p1_recruits_a_different_set_of_muscles_than_p2(model, costs_result):
    fr = costs_result.frames
    names = [m.name for m in model.muscles]
    smin_force = np.array([m.pcsa * m.stress_min for m in model.muscles])
    margin = 1e-3 * f_max(model)

    def recruited(key: str) -> set[str]:
        F = np.stack([fr[f"F_{m}_{key}"] for m in names], axis=1)
        return {m for i, m in enumerate(names) if np.any(F[:, i] > smin_force[i] + margin[i])}

    p1, p2 = recruited("stress_p1"), recruited("stress_p2")
    assert len(p1) < len(p2) and p1 < p2


def test_pseudoinverse_equals_the_qp_where_no_bound_is_active(model, costs_result):
    """Eq. (25) is the p = 2 optimum wherever the QP has no active bound (an identity);
    with release it is the optimum on every frame (a second algorithm against the QP)."""
    fr = costs_result.frames
    names = [m.name for m in model.muscles]
    A = np.array([m.pcsa for m in model.muscles])
    lo = np.array([m.stress_min for m in model.muscles]) * A
    hi = np.array([m.stress_max for m in model.muscles]) * A
    F = np.stack([fr[f"F_{m}_stress_p2"] for m in names], axis=1)
    interior = np.all((F > lo + 1e-6 * hi) & (F < hi * (1 - 1e-6)), axis=1)
    assert np.all(fr["pseudoinverse_equals_qp"][interior])
    assert np.all(fr["pseudoinverse_release_equals_qp"])
    assert not np.all(fr["pseudoinverse_equals_qp"])  # the paper's one-way clipping


def test_power_cost_is_undetermined_where_nothing_moves(costs_result, traj):
    """The synthetic task starts and ends at rest (raised cosine; after smoothing the joint
    velocities there are below 1e-3 of their peak): eq. (24) costs (nearly) nothing there
    and leaves the forces free; nowhere else."""
    und = costs_result.frames["power_undetermined"]
    assert und[0] and und[-1]
    speed = np.abs(traj.theta_d)
    assert np.all(speed[[0, -1]] < threshold("free_weight") * speed.max(axis=0))
    assert costs_result.values["power_undetermined"] == und.sum() < len(und) / 4


def test_reaction_spread_is_measured_against_its_local_value(costs_result):
    """The elbow reaction changes by 71 % of its local value near peak flexion (≈ 61 N at
    p = 1, ≈ 208 N at p = 3): the spread relative to the local value is at least the spread
    relative to the peak (a limit that must hold, the peak being the largest value)."""
    v = costs_result.values
    assert v["reaction_local_spread"] >= v["reaction_spread"]
    c = next(c for c in costs_result.conclusions if c.key == "reaction")
    assert c.verdict == "contradicted" and v["reaction_local_spread"] > 0.5


# ----------------------------------------------------- every criterion on both sides of its rule
def _sides(rule) -> tuple[dict, dict]:
    """Values that make ``rule`` hold, and values that make it fail."""
    if isinstance(rule, (Below, Above)):
        t = threshold(rule.threshold)
        small, large = {rule.metric: 0.5 * t}, {rule.metric: 2.0 * t}
        return (small, large) if isinstance(rule, Below) else (large, small)
    if isinstance(rule, NonZero):
        return {rule.metric: 3.0}, {rule.metric: 0.0}
    if isinstance(rule, Zero):
        return {rule.metric: 0.0}, {rule.metric: 2.0}
    if isinstance(rule, And):
        ok: dict = {}
        for r in rule.rules:
            ok.update(_sides(r)[0])
        return ok, {**ok, **_sides(rule.rules[0])[1]}
    if isinstance(rule, AllOf):
        return {rule.count: 7.0, rule.total: 7.0}, {rule.count: 0.0, rule.total: 7.0}
    if isinstance(rule, Tiered):
        ok = _sides(rule.supported)[0]
        bad = dict(_sides(rule.supported)[1])
        if rule.partly is not None:
            bad.update(_sides(rule.partly)[1])
        return ok, bad
    raise TypeError(rule)


@pytest.fixture(scope="module")
def all_results(coords_result, costs_result, paths_overhead, decomposition_result):
    return [
        (CoordinatesStudy, coords_result),
        (CostsStudy, costs_result),
        (PathsStudy, paths_overhead),
        (DecompositionStudy, decomposition_result),
    ]


def test_every_criterion_on_both_sides_of_its_threshold(all_results):
    n = 0
    for study, res in all_results:
        criteria = [c for c in study.criteria + study.final if isinstance(c, Criterion)]
        for crit in criteria:
            base = dict(res.values)
            if crit.premise is not None:
                base.update(_sides(crit.premise.rule)[0])
            ok, bad = _sides(crit.rule)
            label = (study.name, crit.key or crit.claim)
            assert crit.judge({**base, **ok}, res.context).verdict == "supported", label
            assert crit.judge({**base, **bad}, res.context).verdict == "contradicted", label
            if crit.premise is not None:
                off = {**base, **ok, **_sides(crit.premise.rule)[1]}
                assert crit.judge(off, res.context).verdict.startswith("not tested"), crit.claim
            n += 1
    assert n >= 14


def test_criteria_are_named_and_read_by_name(all_results):
    for study, res in all_results:
        keys = [c.key for c in study.criteria]
        assert all(keys) and len(set(keys)) == len(keys), study.name
        assert [c.key for c in res.conclusions] == keys


# ------------------------------------------------------------------------------ the report
@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """``symbio reproduce -o tmp`` as a user runs it (another directory, default model)."""
    cwd = tmp_path_factory.mktemp("reproduce")
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "reproduce", "-o", "tmp"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
    )
    return done, cwd / "tmp"


def test_reproduce_exits_zero(reproduced):
    done, _ = reproduced
    assert done.returncode == 0, done.stderr
    assert "SYNTHETIC" in done.stdout


def test_report_has_every_task_with_csv_png_and_conclusions(reproduced, model):
    _, out = reproduced
    text = (out / "report.md").read_text(encoding="utf-8")
    for task in model.tasks:
        folder = out / task.name
        for name in ("coordinates", "paths", "decomposition", "costs"):
            assert (folder / f"{name}.csv").stat().st_size > 0
            assert (folder / f"{name}_summary.csv").exists()
        for fig in ("fig9_motion", "fig10_coordinates", "fig11_paths", "fig11_capacity",
                    "fig12_decomposition", "fig13_costs"):
            assert (folder / f"{fig}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"task {task.name}" in text
        assert "SYNTHETIC" in (folder / "costs.csv").read_text(encoding="utf-8").splitlines()[1]
    for section in ("§6.1", "§6.2", "§6.3", "§6.4", "§7"):
        assert section in text
    # every threshold the verdicts use is printed once, with its value
    assert "| lost_lever | 0.005 m |" in text
    row = next(line for line in text.splitlines() if "cannot decelerate" in line)
    cells = row.split(" | ")
    assert cells[2].startswith("**not tested on this task")  # flexion
    assert cells[3].startswith("**supported**")  # overhead


def test_write_report_single_study(tmp_path, coords_result):
    path = write_report([coords_result], tmp_path)
    assert path == tmp_path / "report.md"
    assert (tmp_path / "fig10_coordinates.png").exists()
    assert "coordinates" in path.read_text(encoding="utf-8")


def test_cli_study_costs(tmp_path, capsys):
    assert main(["study", "costs", str(MODEL), "-o", str(tmp_path), "--P", "2"]) == 0
    assert (tmp_path / "costs.csv").exists()
    assert "§6.4" in capsys.readouterr().out


def test_cli_study_missing_oi_variant_exits_two(tmp_path, capsys):
    other = tmp_path / "limb.toml"
    other.write_text(f'base = "{MODEL.as_posix()}"\n', encoding="utf-8")
    assert main(["study", "paths", str(other), "-o", str(tmp_path / "out")]) == 2
    assert "origin-insertion" in capsys.readouterr().err


def test_cli_study_missing_model_exits_two(tmp_path, capsys):
    assert main(["study", "all", str(tmp_path / "nope.toml")]) == 2
    assert "symbio: error" in capsys.readouterr().err


def test_synthetic_tasks_follow_the_model_file(model):
    """The tasks' angles are the model file's (degrees there, radians here)."""
    t = {x.name: x for x in model.tasks}
    assert list(t) == ["flexion", "overhead", "deep_flexion"]
    assert t["overhead"].angles["S"] == pytest.approx((0.0, math.radians(170)))
    data = synthetic_task(model, task="overhead")
    tr = trajectory_from_data(model, data)
    assert len(data.t) == 90 and data.t[-1] == pytest.approx(1.79)
    k = int(np.argmin(np.abs(tr.t - 1.79 / 2)))
    assert math.degrees(tr.theta[k, 0]) == pytest.approx(170, abs=0.5)
