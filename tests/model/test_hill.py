"""Hill-type units in model files (issue 15): ``[muscles.NAME.physiology]`` and the
settable ``l0`` of effective paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbio.geometry.posture import path_length
from symbio.model import ModelError, load_model, model_to_document, set_parameter
from symbio.model.hill import HillUnit
from symbio.model.muscle_curves import DeGroote2016
from symbio.model.parse import build_model

UNIT = {"optimal_fiber_length": "85.8 mm", "tendon_slack_length": "53.5 mm"}


def _with(unit: dict, muscle: str = "m3"):
    return set_parameter(load_model("upper_limb"), f"muscles.{muscle}.physiology", unit)


def test_defaults_and_units():
    mu = _with(UNIT).muscle("m3")
    u = mu.physiology
    assert u.optimal_fiber_length == pytest.approx(0.0858)
    assert u.tendon_slack_length == pytest.approx(0.0535)
    # F0 defaults to PCSA x sigma_max (500 mm^2 x 0.75 MPa); OpenSim's DeGroote defaults
    assert u.max_isometric_force == pytest.approx(mu.pcsa * mu.stress_max) == pytest.approx(375)
    assert (u.pennation_angle, u.max_contraction_velocity) == (0.0, 10.0)
    assert (u.activation_time, u.deactivation_time, u.min_activation) == (0.015, 0.06, 0.0)
    assert u.passive_force and isinstance(u.curves, DeGroote2016)
    u2 = _with({**UNIT, "max_isometric_force": "1 kN", "pennation_angle": "10 deg",
                "activation_time": "20 ms"}).muscle("m3").physiology
    assert u2.max_isometric_force == pytest.approx(1000.0)
    assert u2.pennation_angle == pytest.approx(math.radians(10))
    assert u2.activation_time == pytest.approx(0.02)
    # muscles without the table stay ideal force generators
    assert _with(UNIT).muscle("m1").physiology is None


@pytest.mark.parametrize("change, key, words", [
    ({"optimal_fiber_length": None}, "optimal_fiber_length", "missing required key"),
    ({"optimal_fiber_length": "-1 mm"}, "optimal_fiber_length", "positive"),
    ({"tendon_slack_length": "3 kg"}, "tendon_slack_length", "length"),
    ({"pennation_angle": "85 deg"}, "pennation_angle", "[0, 80)"),
    ({"max_contraction_velocity": 0}, "max_contraction_velocity", "between 0.001"),
    ({"max_contraction_velocity": "10 m/s"}, "max_contraction_velocity", "number"),
    ({"min_activation": 1.0}, "min_activation", "[0, 0.99]"),
    ({"passive_force": "yes"}, "passive_force", "true or false"),
    ({"curves": "Hill1938"}, "curves", "DeGroote2016"),
    ({"tendon_slack_lenght": "1 mm"}, "tendon_slack_lenght", "unknown key"),
])
def test_bad_values_name_the_key(change, key, words):
    unit = {**UNIT, **{k: v for k, v in change.items() if v is not None}}
    for k, v in change.items():
        if v is None:
            del unit[k]
    with pytest.raises(ModelError) as exc:
        _with(unit)
    assert f"muscles.m3.physiology.{key}" in str(exc.value)
    assert words in str(exc.value)


def test_round_trip_through_the_document():
    model = _with({**UNIT, "pennation_angle": "5 deg", "passive_force": False,
                   "max_isometric_force": "900 N"})
    doc = model_to_document(model)
    assert doc["muscles"]["m3"]["physiology"]["passive_force"] is False
    again = build_model(doc)
    assert again.muscle("m3").physiology == model.muscle("m3").physiology
    # an F0 that is the PCSA default is not written, so a split shares it with the PCSA
    plain = model_to_document(_with(UNIT))["muscles"]["m3"]["physiology"]
    assert "max_isometric_force" not in plain


def test_effective_path_l0_shifts_the_length_by_exactly_the_offset():
    """l = l0 − Σ∫r dθ: setting l0 moves the length by the same amount at every posture
    and leaves the moment arms alone."""
    base = load_model("upper_limb")
    moved = set_parameter(base, "muscles.m3.path.l0", "0.5 m")
    set_l0 = moved.muscle("m3").path.length_offset
    assert set_l0 == 0.5
    shifts = [path_length(moved, {"S": s, "E": e}, "m3") - path_length(base, {"S": s, "E": e},
                                                                          "m3")
              for s, e in [(0.0, 0.1), (0.5, 1.0), (1.2, 2.4)]]
    assert np.ptp(shifts) < 1e-12 and shifts[0] > 0
    assert model_to_document(moved)["muscles"]["m3"]["path"]["l0"] == 0.5
    with pytest.raises(ModelError, match=r"muscles\.m3\.path\.l0.*positive"):
        set_parameter(base, "muscles.m3.path.l0", "-1 m")


def test_force_terms_of_a_unit():
    """F = g a + p with g = F0 f_L f_V cos α, p = F0 f_PE cos α; at the optimal length,
    at rest and without pennation g = F0 (f_L(1) = f_V(0) = 1)."""
    u = HillUnit(max_isometric_force=500.0, optimal_fiber_length=0.1,
                 tendon_slack_length=0.2)
    g, p = u.force_terms(0.3, 0.0)
    assert g == pytest.approx(500.0, rel=1e-12)
    assert p == pytest.approx(500.0 * DeGroote2016().passive_force_length(1.0), rel=1e-12)
    # shortening lowers the force, lengthening raises it (Hill)
    assert u.force_terms(0.3, -0.2)[0] < 500.0 < u.force_terms(0.3, 0.2)[0]
    # no passive force when it is switched off
    off = HillUnit(500.0, 0.1, 0.2, passive_force=False)
    assert off.force_terms(0.35, 0.0)[1] == 0.0
    # pennation: l^M = sqrt((l_MT - l_Ts)^2 + h^2) with h = l_opt sin α0, so at
    # l_MT = l_Ts + l_opt cos α0 the fibre is at its optimal length, pulling at cos α0
    a0 = math.radians(20)
    pen = HillUnit(500.0, 0.1, 0.2, pennation_angle=a0, passive_force=False)
    g, _ = pen.force_terms(0.2 + 0.1 * math.cos(a0), 0.0)
    assert g == pytest.approx(500.0 * math.cos(a0), rel=1e-12)


def test_bundled_hill_variant_puts_fibres_at_optimal_length_at_the_reference_posture():
    """upper_limb_hill's l0 follow the rule its comments state (the fibre at l̃ = 1 at the
    reference posture); m7 and m8 stay ideal."""
    model = load_model("upper_limb_hill")
    ref = dict(model.reference_posture)
    for mu in model.muscles:
        if mu.name in ("m7", "m8"):
            assert mu.physiology is None
            continue
        l_tilde, _, _ = mu.physiology.fiber(path_length(model, ref, mu), 0.0)
        assert abs(l_tilde - 1.0) < 1e-4, (mu.name, l_tilde)
    assert len(model.assumptions) > len(load_model("upper_limb").assumptions)


def test_scaling_a_whole_model_keeps_every_fibre_length_ratio():
    """A uniform χ_L scales every length, the unit's fibre and tendon too: l̃ = l^M/l^M_0
    is unchanged at every posture (an identity)."""
    from symbio.geometry.fibres import fibre_ranges
    from symbio.model import scale_model

    model = load_model("upper_limb_hill")
    scaled = scale_model(model, length=0.8)
    assert scaled.muscle("m4").physiology.tendon_slack_length == pytest.approx(
        0.8 * model.muscle("m4").physiology.tendon_slack_length)
    before, after = fibre_ranges(model), fibre_ranges(scaled)
    for name in before:
        assert after[name].l_tilde_min == pytest.approx(before[name].l_tilde_min, rel=1e-9)
        assert after[name].l_tilde_max == pytest.approx(before[name].l_tilde_max, rel=1e-9)
