"""What must hold mathematically in the four comparisons of seed 004 §6, and the report."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import load_model, split_muscle
from symbio.motion import load_motion
from symbio.solve import solve_motion
from symbio.studies import (
    coordinates_study,
    costs_study,
    decomposition_study,
    paths_study,
    write_report,
)
from symbio.studies.measures import active_mask, f_max

ROOT = Path(__file__).resolve().parents[2]
MODEL = ROOT / "symbio" / "models" / "upper_limb.toml"
MODEL_OI = ROOT / "symbio" / "models" / "upper_limb_oi.toml"


@pytest.fixture(scope="module")
def model():
    return load_model(MODEL)


@pytest.fixture(scope="module")
def traj(model):
    return load_motion(model, "synthetic")


@pytest.fixture(scope="module")
def coords_result(model, traj):
    return coordinates_study(model, traj)


@pytest.fixture(scope="module")
def costs_result(model, traj):
    return costs_study(model, traj, P=3)


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """``symbio reproduce -o tmp`` as a user runs it (another directory, default model)."""
    cwd = tmp_path_factory.mktemp("reproduce")
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "reproduce", "-o", "tmp"],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return done, cwd / "tmp"


def test_joint_and_natural_coordinates_give_the_same_forces(model, coords_result):
    fr = coords_result.frames
    fmax = f_max(model)
    for i, m in enumerate(x.name for x in model.muscles):
        d = np.abs(fr[f"F_{m}_q"] - fr[f"F_{m}_x"])
        assert np.all(np.isfinite(d))
        assert d.max() <= 1e-6 * fmax[i], m
    assert coords_result.metrics["max |F_q - F_x| / F_max"][0] <= 1e-6
    assert coords_result.conclusions[0].verdict == "supported"


def test_joint_and_natural_coordinates_give_the_same_reactions(model, coords_result):
    fr = coords_result.frames
    scale = float(np.max(f_max(model)))
    for j in ("S", "E"):
        for axis in "xy":
            d = np.abs(fr[f"R_{j}_{axis}_q"] - fr[f"R_{j}_{axis}_x"])
            assert d.max() <= 1e-6 * scale


@pytest.mark.parametrize("into", [2, 3])
def test_split_muscle_sum_is_below_the_original_for_p2(model, traj, into):
    """p = 2 with PCSA divided: k equal sub-stresses cost k·σ'² instead of σ², so the
    optimum moves force away from the split muscle wherever it is active."""
    res = decomposition_study(model, traj, muscle="m4", into=into, pcsa="divide")
    fr = res.frames
    orig, total = fr["F_m4_original"], fr["F_m4_sum_of_subs"]
    s0 = solve_motion(model, traj, cost="stress", p=2)
    active = active_mask(model, s0, margin=1e-3)[:, [m.name for m in model.muscles].index("m4")]
    assert active.sum() > 0
    assert np.all(total[active] < orig[active])
    # the sub-muscles are identical, so they share the force equally
    subs = [c for c in fr if c.startswith("F_m4") and c[4:5].isalpha() and len(c) == 5]
    assert len(subs) == into
    for c in subs:
        np.testing.assert_allclose(fr[c], total / into, rtol=1e-6, atol=1e-6)
    # someone takes up the difference: the equations of motion still hold
    assert res.summary["max_increase_N"][0] > 0


def test_split_muscle_model_solves_the_same_motion(model, traj):
    split = split_muscle(model, "m4", 2)
    sol = solve_motion(split, traj)
    assert (sol.status == "optimal").all()
    assert np.nanmax(sol.residual) < 1e-6


def test_p1_recruits_a_different_set_of_muscles_than_p2(model, costs_result):
    fr = costs_result.frames
    names = [m.name for m in model.muscles]
    smin_force = np.array([m.pcsa * m.stress_min for m in model.muscles])
    margin = 1e-3 * f_max(model)

    def recruited(key: str) -> set[str]:
        F = np.stack([fr[f"F_{m}_{key}"] for m in names], axis=1)
        return {m for i, m in enumerate(names) if np.any(F[:, i] > smin_force[i] + margin[i])}

    p1, p2 = recruited("stress_p1"), recruited("stress_p2")
    assert p1 != p2
    assert len(p2 - p1) > 0  # the non-linear solution recruits other muscles as well


def test_pseudoinverse_equal_frames_are_counted_consistently(model, costs_result):
    fr = costs_result.frames
    names = [m.name for m in model.muscles]
    fmax = f_max(model)
    d = np.stack(
        [np.abs(fr[f"F_{m}_pseudoinverse"] - fr[f"F_{m}_stress_p2"]) for m in names], axis=1
    )
    equal = np.nanmax(d / fmax, axis=1) < 1e-6
    np.testing.assert_array_equal(equal, fr["pseudoinverse_equals_qp"])
    assert costs_result.metrics["frames pseudoinverse == QP (1e-6 F_max)"][0] == equal.sum()


def test_observed_reaction_variation_across_costs(costs_result):
    """Observed, not asserted (the paper's claim is qualitative): print how much the elbow
    reaction varies across p = 1..3 compared with the muscle forces."""
    r = costs_result.metrics["spread of |R_E| over p = 1..3 / peak |R_E|"][0]
    f = next(v for k, (v, _) in costs_result.metrics.items() if k.startswith("spread of F"))
    print(
        f"\nobserved: |R_E| spread {100 * r:.1f} % of its peak; muscle forces up to {100 * f:.1f} %"
    )
    assert np.isfinite(r) and np.isfinite(f)


def test_paths_study_reports_infeasible_frames(model, traj):
    res = paths_study(model, load_model(MODEL_OI), traj)
    bad = res.frames["status_oi"] != "optimal"
    assert res.metrics["infeasible frames, origin-insertion paths"][0] == bad.sum()
    assert np.all(np.isnan(res.frames["F_m5_oi"][bad]))
    # effective paths keep the Table 1 moment arm about E (|r| ≥ 20 mm over the motion)
    assert np.min(np.abs(res.frames["r_E_m5_effective"])) > 0.019
    assert res.conclusions[1].verdict  # a verdict is always stated, never hidden


def test_reproduce_exits_zero(reproduced):
    done, _ = reproduced
    assert done.returncode == 0, done.stderr
    assert "SYNTHETIC" in done.stdout


def test_report_folder_has_csv_png_and_report(reproduced):
    _, out = reproduced
    for name in ("coordinates", "paths", "decomposition", "costs"):
        assert (out / f"{name}.csv").stat().st_size > 0
        assert (out / f"{name}_summary.csv").exists()
    for fig in (
        "fig9_motion",
        "fig10_coordinates",
        "fig11_paths",
        "fig12_decomposition",
        "fig13_costs",
    ):
        png = out / f"{fig}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "SYNTHETIC" in text
    for section in ("§6.1", "§6.2", "§6.3", "§6.4", "§7"):
        assert section in text
    assert "SYNTHETIC" in (out / "costs.csv").read_text(encoding="utf-8").splitlines()[1]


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


def test_paths_infeasibility_claim_is_judged_only_where_the_task_can_test_it(model, traj):
    """On the synthetic flexion task no frame needs extensor torque at the elbow (nor at the
    shoulder, where m7 keeps a lever anyway): the claim that origin–insertion triceps make the
    problem infeasible cannot be tested there, and the verdict says so, with the counts."""
    res = paths_study(model, load_model(MODEL_OI), traj)
    c = res.conclusions[1]
    assert c.verdict.startswith("not tested on this task")
    assert "E extensor torque needed on 0 of 360 frames" in c.verdict
    assert res.values["frames_lever_lost_under_demand"] == 0
