"""The upper-limb models load with the values of seed 004 (Tables 1 and 2, §2), in SI."""

from __future__ import annotations

import dataclasses
import math

import pytest
import tomlkit

from symbio.model import (
    ConstantMomentArm,
    EffectivePath,
    ModelError,
    PointsPath,
    PolynomialMomentArm,
    build_model,
    content_hash,
    load_model,
    loads_model,
    model_to_document,
)

from ._util import MODELS, UPPER, UPPER_M4SPLIT, UPPER_OI, edit, upper_text, write

# seed 004, Table 2: m [kg], l [m], ξ_C [m], η_C [m], J_C [kg m²]
TABLE2 = {
    "S1": (3.2, 0.311, 0.184, -0.016, 0.035),
    "S2": (5.2, 0.295, 0.256, -0.005, 0.022),
}
# seed 004, Table 1: A [mm²], a [mm/deg³], b [mm/deg²], c [mm/deg], d [mm]
TABLE1 = {
    "m1": (150, (5.864e-05, -2.500e-02, 2.831e00, -2.760e01)),
    "m2": (300, (1.852e-05, -7.460e-03, 8.405e-01, -8.600e00)),
    "m3": (500, (4.321e-05, -1.587e-02, 1.671e00, -2.020e01)),
    "m4": (750, (4.321e-05, -1.976e-02, 2.587e00, -5.740e01)),
    "m5": (500, (-6.173e-06, 2.698e-03, -2.754e-01, 2.920e01)),
    "m6": (900, (-6.173e-06, 2.698e-03, -2.754e-01, 2.920e01)),
    "m7": (1500, None),
    "m8": (1500, None),
}
# flexor (+) or extensor (−) at S and E, from the muscles' anatomy (Fig. 1)
ACTION = {
    "m1": {"E": "flexor"},
    "m2": {"E": "flexor"},
    "m3": {"E": "flexor"},
    "m4": {"S": "flexor", "E": "flexor"},
    "m5": {"S": "extensor", "E": "extensor"},
    "m6": {"E": "extensor"},
    "m7": {"S": "extensor"},
    "m8": {"S": "flexor"},
}


def table1_mm(muscle: str, alpha_deg: float) -> float:
    """r_Ej(α) of eq. (1) in mm, α in degrees, straight from Table 1."""
    a, b, c, d = TABLE1[muscle][1]
    return a * alpha_deg**3 + b * alpha_deg**2 + c * alpha_deg + d


@pytest.fixture(scope="module")
def upper():
    return load_model(UPPER)


def test_topology(upper):
    assert upper.name == "upper_limb"
    assert upper.dof == 2
    assert upper.support.name == "S0" and upper.support.motion == "prescribed"
    assert [s.name for s in upper.segments] == ["S1", "S2"]
    assert [(j.name, j.parent, j.child) for j in upper.joints] == [
        ("S", "S0", "S1"),
        ("E", "S1", "S2"),
    ]
    # the elbow sits at the distal end of the arm, the shoulder at the support origin
    assert upper.joint("E").at == pytest.approx((0.311, 0.0))
    assert upper.joint("S").at == (0.0, 0.0)
    assert [m.name for m in upper.muscles] == [f"m{i}" for i in range(1, 9)]
    assert upper.gravity == pytest.approx(9.81)


def test_segments_are_table2_in_si(upper):
    for name, (m, length, xi, eta, j) in TABLE2.items():
        s = upper.segment(name)
        assert s.mass == pytest.approx(m, rel=1e-12)
        assert s.length == pytest.approx(length, rel=1e-12)
        assert s.com == pytest.approx((xi, eta), rel=1e-12)
        assert s.inertia == pytest.approx(j, rel=1e-12)


def test_pcsa_and_stress_bounds(upper):
    for name, (area_mm2, _) in TABLE1.items():
        m = upper.muscle(name)
        assert m.pcsa == pytest.approx(area_mm2 * 1e-6, rel=1e-12)
        assert m.stress_min == pytest.approx(1.0e4, rel=1e-12)  # 0.01 MPa
        assert m.stress_max == pytest.approx(7.5e5, rel=1e-12)  # 0.75 MPa
    assert upper.muscle("m1").pcsa == pytest.approx(1.5e-4, rel=1e-12)
    # F_max = A σ_max: m7 1500 mm² × 0.75 MPa = 1125 N, F_min = 15 N
    assert upper.muscle("m7").force_max == pytest.approx(1125.0, rel=1e-12)
    assert upper.muscle("m7").force_min == pytest.approx(15.0, rel=1e-12)
    assert (upper.stress_min, upper.stress_max) == pytest.approx((1e4, 7.5e5))


def test_crossed_joints_and_actions(upper):
    for name, actions in ACTION.items():
        m = upper.muscle(name)
        assert isinstance(m.path, EffectivePath)
        assert upper.crossed_joints(m) == [j for j in ("S", "E") if j in actions]
        for joint, action in actions.items():
            assert m.path.crossing(joint).action == action


def test_shoulder_moment_arms_are_25_mm(upper):
    for name in ("m4", "m5", "m7", "m8"):
        c = upper.muscle(name).path.crossing("S")
        assert isinstance(c.moment_arm, ConstantMomentArm)
        assert c.moment_arm.value == pytest.approx(0.025, rel=1e-12)
        sign = 1.0 if ACTION[name]["S"] == "flexor" else -1.0
        for theta in (-0.5, 0.0, 1.0, 2.5):
            assert c.signed_moment_arm(theta) == pytest.approx(sign * 0.025, rel=1e-12)


@pytest.mark.parametrize("muscle", ["m1", "m2", "m3", "m4", "m5", "m6"])
@pytest.mark.parametrize("alpha_deg", [30.0, 60.0, 90.0, 120.0, 150.0, 180.0])
def test_elbow_polynomials_are_table1(upper, muscle, alpha_deg):
    c = upper.muscle(muscle).path.crossing("E")
    assert isinstance(c.moment_arm, PolynomialMomentArm)
    assert c.moment_arm.variable == "included_angle"
    theta = math.pi - math.radians(alpha_deg)  # α = 180° − θ (DESIGN.md)
    expected_m = table1_mm(muscle, alpha_deg) * 1e-3
    assert c.moment_arm.magnitude(theta) == pytest.approx(expected_m, rel=1e-9, abs=1e-12)
    sign = 1.0 if ACTION[muscle]["E"] == "flexor" else -1.0
    assert c.signed_moment_arm(theta) == pytest.approx(sign * expected_m, rel=1e-9, abs=1e-12)


def test_biceps_check_of_design_notes(upper):
    """DESIGN.md: BBC (m4) has ~47 mm at α = 90° and ~20 mm at α = 180°."""
    arm = upper.muscle("m4").path.crossing("E").moment_arm
    assert arm.magnitude(math.pi / 2) == pytest.approx(0.047, abs=0.5e-3)  # θ = 90° ⇔ α = 90°
    assert arm.magnitude(0.0) == pytest.approx(0.020, abs=0.5e-3)  # full extension, α = 180°


def test_moment_arms_positive_over_the_working_range(upper):
    """The Table 1 fits are magnitudes: positive for α in 30°…180°."""
    for name in ("m1", "m2", "m3", "m4", "m5", "m6"):
        arm = upper.muscle(name).path.crossing("E").moment_arm
        for alpha in range(30, 181, 5):
            assert arm.magnitude(math.pi - math.radians(alpha)) > 0, (name, alpha)


def test_reference_posture(upper):
    assert upper.reference_posture == pytest.approx({"S": math.pi / 6, "E": math.pi / 2})


def test_effective_origins_are_in_si(upper):
    assert upper.muscle("m1").path.origin.body == "S1"
    assert upper.muscle("m1").path.origin.at == pytest.approx((0.200, 0.010))
    assert upper.muscle("m5").path.origin.at == pytest.approx((-0.025, -0.025))
    assert upper.muscle("m4").path.insertion_body == "S2"


# --- round trip and content hash -----------------------------------------------------------
def test_to_document_round_trip(upper):
    doc = model_to_document(upper)
    again = build_model(doc)
    assert again == upper
    assert content_hash(again) == content_hash(upper)
    assert again.reference_posture == upper.reference_posture
    assert again.assumptions == upper.assumptions


def test_to_document_round_trip_through_toml_text(tmp_path, upper):
    text = tomlkit.dumps(model_to_document(upper))
    again = load_model(write(tmp_path, text))
    assert again == upper
    assert content_hash(again) == content_hash(upper)


@pytest.mark.parametrize("path", [UPPER, UPPER_OI, UPPER_M4SPLIT])
def test_every_model_round_trips(path):
    m = load_model(path)
    again = build_model(model_to_document(m))
    assert again == m and content_hash(again) == content_hash(m)


def test_same_model_in_other_units_has_the_same_hash(upper):
    text = upper_text()
    for old, new in [
        ('mass = "3.2 kg"', 'mass = "3200 g"'),
        ('length = "0.311 m"', 'length = "311 mm"'),
        ('length = "0.295 m"', "length = 0.295"),
        ('["0.184 m", "-0.016 m"]', '["18.4 cm", "-16 mm"]'),
        ('inertia = "0.035 kg m^2"', 'inertia = "350 kg cm^2"'),
        ('stress_min = "0.01 MPa"', 'stress_min = "10 kPa"'),
        ('stress_max = "0.75 MPa"', "stress_max = 750000"),
        ('pcsa = "150 mm^2"', "pcsa = 1.5e-4"),
        ('gravity = "9.81 m/s^2"', "gravity = 9.81"),
        ('position = ["0 m", "0 m"]', "position = [0, 0.0]"),
    ]:
        text = edit(text, old, new)
    text = text.replace('"25 mm"', '"2.5 cm"')
    other = loads_model(text, file="other_units.toml")
    assert other == upper
    assert content_hash(other) == content_hash(upper)


def test_hash_changes_with_the_content(upper):
    text = edit(upper_text(), '"3.2 kg"', '"3.3 kg"')
    assert content_hash(loads_model(text)) != content_hash(upper)
    renamed = dataclasses.replace(upper, name="other")
    assert content_hash(renamed) != content_hash(upper)


def test_hash_ignores_what_equality_ignores(upper):
    """Equal models give equal hashes: report posture and assumptions are not content."""
    text = edit(upper_text(), 'reference_posture = { S = "30 deg", E = "90 deg" }', "")
    other = loads_model(text)
    other = dataclasses.replace(other, assumptions=("something else",))
    assert other == upper
    assert content_hash(other) == content_hash(upper)


def test_hash_is_hex_sha256(upper):
    h = content_hash(upper)
    assert len(h) == 64 and int(h, 16) >= 0


def test_source_is_recorded(upper):
    assert upper.source == str(UPPER)


# --- variants ------------------------------------------------------------------------------
def test_oi_variant(upper):
    oi = load_model(UPPER_OI)
    assert oi.name == "upper_limb_oi"
    assert [m.name for m in oi.muscles] == [m.name for m in upper.muscles]
    for name in ("m5", "m6"):
        assert isinstance(oi.muscle(name).path, PointsPath)
        assert oi.muscle(name).pcsa == upper.muscle(name).pcsa
    m5, m6 = oi.muscle("m5").path, oi.muscle("m6").path
    assert (m5.origin.body, m5.insertion.body) == ("S0", "S2")
    assert m5.origin.at == pytest.approx((0.0, -0.030))
    assert m5.insertion.at == pytest.approx((-0.025, 0.0))
    assert (m6.origin.body, m6.insertion.body) == ("S1", "S2")
    assert m6.origin.at == pytest.approx((0.120, 0.0))
    assert oi.crossed_joints("m5") == ["S", "E"]
    assert oi.crossed_joints("m6") == ["E"]
    for name in ("m1", "m2", "m3", "m4", "m7", "m8"):
        assert oi.muscle(name) == upper.muscle(name)
    assert oi.segments == upper.segments and oi.joints == upper.joints
    assert len(oi.assumptions) == len(upper.assumptions) + 1
    assert content_hash(oi) != content_hash(upper)


def test_m4split_variant(upper):
    split = load_model(UPPER_M4SPLIT)
    assert split.name == "upper_limb_m4split"
    names = [m.name for m in split.muscles]
    assert names == ["m1", "m2", "m3", "m4a", "m4b", "m5", "m6", "m7", "m8"]
    m4 = upper.muscle("m4")
    for n in ("m4a", "m4b"):
        sub = split.muscle(n)
        assert sub.pcsa == pytest.approx(375e-6, rel=1e-12)  # 750 mm² / 2
        assert sub.path == m4.path
        assert (sub.stress_min, sub.stress_max) == (m4.stress_min, m4.stress_max)
    total = sum(m.pcsa for m in split.muscles)
    assert total == pytest.approx(sum(m.pcsa for m in upper.muscles), rel=1e-12)


def test_variant_relative_base_is_resolved_against_the_variant(tmp_path):
    sub = tmp_path / "deep" / "er"
    sub.mkdir(parents=True)
    (tmp_path / "base.toml").write_text(upper_text(), encoding="utf-8")
    v = write(sub, 'base = "../../base.toml"\n[model]\nname = "v"\n', "v.toml")
    m = load_model(v)
    assert m.name == "v" and m.source == str(v)


def test_variant_of_a_variant(tmp_path):
    (tmp_path / "upper_limb.toml").write_text(upper_text(), encoding="utf-8")
    (tmp_path / "oi.toml").write_text(UPPER_OI.read_text(encoding="utf-8"), encoding="utf-8")
    v = write(
        tmp_path,
        'base = "oi.toml"\n[model]\nname = "oi_split"\n'
        '[[changes]]\nop = "split"\nmuscle = "m6"\ninto = 3\npcsa = "copy"\n',
        "oi_split.toml",
    )
    m = load_model(v)
    assert [x.name for x in m.muscles if x.name.startswith("m6")] == ["m6a", "m6b", "m6c"]
    for n in ("m6a", "m6b", "m6c"):
        assert isinstance(m.muscle(n).path, PointsPath)
        assert m.muscle(n).pcsa == pytest.approx(900e-6)


def test_variant_set_scale_rename(tmp_path):
    text = f"""base = "{UPPER.as_posix()}"
[[changes]]
op = "set"
key = "segments.S1.mass"
value = "3.3 kg"
[[changes]]
op = "scale"
length = {{ S2 = 1.1 }}
[[changes]]
op = "rename"
name = "renamed"
"""
    m = load_model(write(tmp_path, text, "v.toml"))
    assert m.name == "renamed"
    assert m.segment("S1").mass == pytest.approx(3.3)
    assert m.segment("S2").length == pytest.approx(0.295 * 1.1)
    assert m.segment("S1").length == pytest.approx(0.311)


def test_loads_model_of_each_file_matches_load_model():
    for path in (UPPER, UPPER_OI, UPPER_M4SPLIT):
        a = load_model(path)
        b = loads_model(path.read_text(encoding="utf-8"), file=str(path), base_dir=MODELS)
        assert a == b


def test_plain_si_numbers_and_defaults(tmp_path):
    """A model written in bare SI numbers, with the optional keys left out, is valid."""
    text = """
[support]
[segments.A]
mass = 2
length = 0.5
com = [0.25, 0]
inertia = 0.04
[joints.J]
parent = "S0"
child = "A"
[muscles.f.path]
type = "effective"
origin = { body = "S0", at = [0.05, 0] }
insertion = { body = "A" }
joints.J = { action = "flexor", moment_arm = 0.03 }
"""
    with pytest.raises(ModelError) as info:  # pcsa is required
        loads_model(text)
    assert "pcsa" in str(info.value)
    m = loads_model(text.replace("[muscles.f.path]", "[muscles.f]\npcsa = 1e-4\n[muscles.f.path]"))
    assert m.support.motion == "fixed" and m.support.position == (0.0, 0.0)
    assert m.gravity == pytest.approx(9.81)
    assert m.joint("J").at == (0.0, 0.0)
    assert m.reference_posture == {"J": 0.0}
    assert m.muscle("f").path.crossing("J").signed_moment_arm(0.3) == pytest.approx(0.03)
