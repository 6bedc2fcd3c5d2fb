"""The studies with Hill-type muscles (issue 15): ``Study.run(..., muscles="phys2")`` and
``symbio study --muscle-model``."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import load_model
from symbio.motion import load_motion
from symbio.studies import CoordinatesStudy, DecompositionStudy
from symbio.studies.measures import active_mask, f_max


@pytest.fixture(scope="module")
def hill():
    return load_model("upper_limb_hill")


def test_coordinates_study_with_physiology_still_finds_the_forms_equal(hill):
    """§6.1 with Hill-type units: the verdict is computed from the physiological forces
    (relative to F₀), and the run says which muscles it used."""
    traj = load_motion(hill, "synthetic")
    res = CoordinatesStudy().run(hill, traj, muscles="phys2")
    first = res.conclusions[0]
    assert first.verdict == "supported", first
    assert any(n.startswith("muscles: phys2") for n in res.notes)
    # F_max of a physiological run is the units' F₀ (A σ_max for the ideal m7, m8)
    expected = [mu.physiology.max_isometric_force if mu.physiology else mu.force_max
                for mu in hill.muscles]
    np.testing.assert_allclose(res.summary["F_max_N"], expected)


def test_split_muscle_shares_its_f0_like_its_pcsa(hill):
    from symbio.model import split_muscle

    split = split_muscle(hill, "m4", 2, pcsa=[0.25, 0.75])
    f0 = hill.muscle("m4").physiology.max_isometric_force
    assert split.muscle("m4a").physiology.max_isometric_force == pytest.approx(0.25 * f0)
    assert split.muscle("m4b").physiology.max_isometric_force == pytest.approx(0.75 * f0)
    traj = load_motion(hill, "synthetic")
    res = DecompositionStudy("m4", 2, "divide").run(hill, traj, muscles="phys2")
    assert res.conclusions  # judged on the physiological forces


def test_active_means_activation_above_its_minimum(hill):
    from symbio.solve import solve_motion

    sol = solve_motion(hill, "synthetic", muscles="phys2")
    mask = active_mask(hill, sol)
    # a_min = 0 for m1, margin 1e-3 (the "active" threshold, then of 1 − a_min)
    assert np.array_equal(mask[:, 0], sol.activation()[:, 0] > 1e-3)
    assert mask[:, 0].any() and not mask[:, 0].all()
    assert np.allclose(f_max(hill, sol)[:6], [mu.physiology.max_isometric_force
                                               for mu in hill.muscles[:6]])


def test_cli_study_refuses_what_has_no_physiological_form(tmp_path, capsys):
    assert main(["study", "costs", "upper_limb_hill", "--muscle-model", "phys3", "-q",
                 "-o", str(tmp_path / "r")]) == 2
    assert "regularized power" in capsys.readouterr().err
    assert main(["study", "montecarlo", "upper_limb_hill", "--muscle-model", "phys2", "-q",
                 "-o", str(tmp_path / "r")]) == 2
    assert main(["study", "coordinates", "upper_limb", "--muscle-model", "phys2", "-q",
                 "-o", str(tmp_path / "r")]) == 2
    assert "physiology" in capsys.readouterr().err
    assert main(["study", "coordinates", "upper_limb_hill", "--muscle-model", "phys2", "-q",
                 "-o", str(tmp_path / "ok")]) == 0
    report = (tmp_path / "ok" / "report.md").read_text()
    # each verdict with ideal muscles and with the Hill units, and what changed
    assert "| task ideal | task phys2 |" in report
    assert ("verdicts with phys2 muscles against ideal ones: 0 of 4 conclusions judged both "
            "times change") in report
    assert "judged both times change" in capsys.readouterr().out


def test_verdict_changes_compare_the_verdicts_not_their_reasons():
    from symbio.studies.criteria import Conclusion
    from symbio.studies.report import verdict_changes

    class Result:  # the two attributes verdict_changes reads of a StudyResult
        def __init__(self, name, conclusions, notes=()):
            self.name, self.conclusions, self.final, self.notes = name, conclusions, [], notes

    def c(claim, verdict):
        return Conclusion("§x", claim, "evidence", verdict)

    ideal = [Result("s", [c("a", "supported"), c("b", "not tested on this task: reason 1"),
                          c("d", "supported")])]
    phys = [Result("s", [c("a", "contradicted"), c("b", "not tested on this task: reason 2"),
                         c("d", "supported")], ["muscles: phys3 — ..."])]
    ch = verdict_changes(ideal, phys)
    assert ch.muscles == "phys3" and ch.judged == 2 and ch.untested == ["§x b"]
    assert ch.changed == [("§x a", "supported", "contradicted")]
    assert "1 of 2 conclusions judged both times change" in ch.summary()
    assert "1 not judged both times" in ch.summary()


def test_costs_study_with_physiology_leaves_the_pseudoinverse_untested(hill):
    from symbio.studies import CostsStudy

    traj = load_motion(hill, "synthetic")
    res = CostsStudy(P=2).run(hill, traj, muscles="phys2")
    by_key = {c.key: c for c in res.conclusions}
    assert by_key["pinv"].verdict.startswith("not tested")
    assert "Hill-type muscles have no pseudoinverse" in by_key["pinv"].verdict or (
        "no pseudoinverse" in by_key["pinv"].verdict)
    assert not by_key["recruitment"].verdict.startswith("not tested")
