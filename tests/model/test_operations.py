"""Study operations on a loaded model: split, replace_path, set_parameter, scale, rename."""

from __future__ import annotations

import dataclasses
import math

import pytest

from symbio.model import (
    EffectivePath,
    ModelError,
    PointsPath,
    content_hash,
    load_model,
    model_to_document,
    rename,
    replace_path,
    scale_model,
    set_parameter,
    split_muscle,
)

from ._util import UPPER, UPPER_OI


@pytest.fixture(scope="module")
def upper():
    return load_model(UPPER)


@pytest.fixture(scope="module")
def pristine():
    """A second copy, never passed to an operation, to check inputs are not changed."""
    return load_model(UPPER)


def names(model):
    return [m.name for m in model.muscles]


# --- split ---------------------------------------------------------------------------------
def test_split_divide(upper):
    s = split_muscle(upper, "m4")
    assert names(s) == ["m1", "m2", "m3", "m4a", "m4b", "m5", "m6", "m7", "m8"]
    for n in ("m4a", "m4b"):
        assert s.muscle(n).pcsa == pytest.approx(750e-6 / 2, rel=1e-12)
        assert s.muscle(n).path == upper.muscle("m4").path
        assert "m4" in s.muscle(n).full_name and "biceps" in s.muscle(n).full_name
    # total capacity unchanged: Σ F_max = 750 mm² × 0.75 MPa
    assert s.muscle("m4a").force_max + s.muscle("m4b").force_max == pytest.approx(562.5)


def test_split_into_three(upper):
    s = split_muscle(upper, "m6", 3)
    assert names(s)[5:8] == ["m6a", "m6b", "m6c"]
    for n in ("m6a", "m6b", "m6c"):
        assert s.muscle(n).pcsa == pytest.approx(300e-6, rel=1e-12)


def test_split_copy(upper):
    s = split_muscle(upper, "m1", 2, pcsa="copy")
    assert [s.muscle(n).pcsa for n in ("m1a", "m1b")] == pytest.approx([150e-6, 150e-6])


def test_split_fractions(upper):
    s = split_muscle(upper, "m7", 2, pcsa=[0.25, 0.75], names=["m7_deep", "m7_sup"])
    assert names(s)[6:8] == ["m7_deep", "m7_sup"]
    assert s.muscle("m7_deep").pcsa == pytest.approx(0.25 * 1500e-6, rel=1e-12)
    assert s.muscle("m7_sup").pcsa == pytest.approx(0.75 * 1500e-6, rel=1e-12)


def test_split_many_gets_numbered_names(upper):
    s = split_muscle(upper, "m8", 27)
    assert names(s)[7:] == [f"m8_{i}" for i in range(1, 28)]


def test_split_twice(upper):
    s = split_muscle(split_muscle(upper, "m4"), "m4a", names=["x", "y"])
    assert names(s)[3:6] == ["x", "y", "m4b"]
    assert s.muscle("x").pcsa == pytest.approx(750e-6 / 4)


@pytest.mark.parametrize(
    ("kwargs", "key", "phrase"),
    [
        ({"muscle": "m44"}, "muscle", "no muscle 'm44'"),
        ({"muscle": "biceps"}, "muscle", "no muscle"),
        ({"into": 1}, "into", "≥ 2"),
        ({"into": True}, "into", "≥ 2"),
        ({"into": 2.0}, "into", "≥ 2"),
        ({"into": 2**63 - 1}, "into", "≤"),  # a typo must not hang
        ({"names": ["a"]}, "names", "2 distinct names"),
        ({"names": ["a", "a"]}, "names", "2 distinct names"),
        ({"names": ["a", ""]}, "names", "2 distinct names"),
        ({"names": ["S1", "a"]}, "names", "already used"),
        ({"names": ["m5", "a"]}, "names", "already used"),
        ({"pcsa": "half"}, "pcsa", "'divide', 'copy'"),
        ({"pcsa": "devide"}, "pcsa", "did you mean 'divide'"),
        ({"pcsa": [0.5, 0.6]}, "pcsa", "summing to 1"),
        ({"pcsa": [1.5, -0.5]}, "pcsa", "positive"),
        ({"pcsa": [1.0]}, "pcsa", "2 positive fractions"),
        ({"pcsa": ["0.5", "0.5"]}, "pcsa", "fractions"),
        ({"pcsa": 2}, "pcsa", "fractions"),
    ],
)
def test_split_errors(upper, kwargs, key, phrase):
    args = {"muscle": "m4", "into": 2, **kwargs}
    muscle, into = args.pop("muscle"), args.pop("into")
    with pytest.raises(ModelError) as info:
        split_muscle(upper, muscle, into, **args)
    assert info.value.key == key
    assert phrase in info.value.message


def test_split_keeping_a_name_of_the_original_is_allowed(upper):
    s = split_muscle(upper, "m4", names=["m4", "m4x"])
    assert names(s)[3:5] == ["m4", "m4x"]


# --- replace_path --------------------------------------------------------------------------
OI_M6 = {
    "type": "points",
    "origin": {"body": "S1", "at": ["120 mm", "0 mm"]},
    "insertion": {"body": "S2", "at": ["-25 mm", "0 mm"]},
}


def test_replace_effective_by_points(upper):
    path = {k: (dict(v) if isinstance(v, dict) else v) for k, v in OI_M6.items()}
    m = replace_path(upper, "m6", path)
    assert path == OI_M6  # the argument is not changed
    p = m.muscle("m6").path
    assert isinstance(p, PointsPath)
    assert [pt.body for pt in p.points] == ["S1", "S2"]
    assert p.points[0].at == pytest.approx((0.12, 0.0))
    assert p.points[1].at == pytest.approx((-0.025, 0.0))
    assert m.crossed_joints("m6") == ["E"]
    assert m.muscle("m6").pcsa == upper.muscle("m6").pcsa
    assert m.muscles[:5] == upper.muscles[:5] and m.muscles[6:] == upper.muscles[6:]


def test_replace_with_via_points(upper):
    path = {
        "type": "points",
        "origin": {"body": "S0", "at": [0.0, -0.03]},
        "via": [{"body": "S1", "at": ["300 mm", "-15 mm"]}],
        "insertion": {"body": "S2", "at": ["-25 mm", "0 mm"]},
    }
    m = replace_path(upper, "m5", path)
    assert len(m.muscle("m5").path.points) == 3
    assert m.crossed_joints("m5") == ["S", "E"]


def test_replace_points_by_effective_gives_back_the_base(upper):
    oi = load_model(UPPER_OI)
    back = oi
    for name in ("m5", "m6"):
        doc = model_to_document(upper)["muscles"][name]["path"]
        back = replace_path(back, name, doc)
        assert isinstance(back.muscle(name).path, EffectivePath)
    assert back.muscles == upper.muscles
    assert content_hash(rename(back, "upper_limb")) == content_hash(
        dataclasses.replace(upper, title=back.title)
    )


def test_replace_path_with_file_units(upper):
    path = {
        "type": "effective",
        "origin": {"body": "S1", "at": ["120 mm", "-10 mm"]},
        "insertion": {"body": "S2"},
        "joints": {"E": {"action": "extensor", "moment_arm": "2 cm"}},
    }
    m = replace_path(upper, "m6", path)
    c = m.muscle("m6").path.crossing("E")
    assert c.signed_moment_arm(1.0) == pytest.approx(-0.02)


@pytest.mark.parametrize(
    ("muscle", "path", "key", "phrase"),
    [
        ("m9", OI_M6, "muscle", "no muscle 'm9'"),
        ("m6", {**OI_M6, "type": "curved"}, "path.type", "'points', 'effective'"),
        ("m6", {**OI_M6, "origin": {"body": "S3", "at": [0, 0]}}, "path.origin.body", "S3"),
        ("m6", {**OI_M6, "origin": {"body": "S2", "at": [0, 0]}}, "path", "crosses no joint"),
        ("m6", {**OI_M6, "insertion": {"body": "S2"}}, "path.insertion.at", "missing"),
        ("m6", {"type": "points", "origin": OI_M6["origin"]}, "path.insertion", "missing"),
        ("m6", "S1 to S2", "path", "expected a table"),
        (
            "m6",
            {
                "type": "effective",
                "origin": {"body": "S1", "at": [0.1, 0]},
                "insertion": {"body": "S2"},
                "joints": {"S": {"action": "extensor", "moment_arm": 0.02}},
            },
            "path.joints.S",
            "does not cross",
        ),
    ],
)
def test_replace_path_errors(upper, muscle, path, key, phrase):
    with pytest.raises(ModelError) as info:
        replace_path(upper, muscle, path)
    assert info.value.key == key, str(info.value)
    assert phrase in info.value.message


# --- set_parameter -------------------------------------------------------------------------
def test_set_mass_with_units(upper):
    m = set_parameter(upper, "segments.S1.mass", "3300 g")
    assert m.segment("S1").mass == pytest.approx(3.3)
    assert m.segment("S2") == upper.segment("S2")
    assert m.muscles == upper.muscles


def test_set_polynomial_coefficient_by_index(upper):
    key = "muscles.m4.path.joints.E.moment_arm.coefficients[3]"
    m = set_parameter(upper, key, "-50 mm")
    new = m.muscle("m4").path.crossing("E").moment_arm
    old = upper.muscle("m4").path.crossing("E").moment_arm
    # d is the constant term: r shifts by −50 − (−57.4) = 7.4 mm at every angle
    for theta in (0.0, 0.7, math.pi / 2, 2.0):
        assert new.magnitude(theta) - old.magnitude(theta) == pytest.approx(7.4e-3, abs=1e-12)


def test_set_cubic_coefficient_with_units_per_degree(upper):
    key = "muscles.m4.path.joints.E.moment_arm.coefficients[0]"
    m = set_parameter(upper, key, "5e-5 mm/deg^3")
    new = m.muscle("m4").path.crossing("E").moment_arm
    old = upper.muscle("m4").path.crossing("E").moment_arm
    for alpha_deg in (60.0, 90.0, 150.0):
        theta = math.pi - math.radians(alpha_deg)
        expected = (5e-5 - 4.321e-05) * alpha_deg**3 * 1e-3
        assert new.magnitude(theta) - old.magnitude(theta) == pytest.approx(expected, rel=1e-9)


def test_set_plain_number_means_si(upper):
    m = set_parameter(upper, "muscles.m4.path.joints.S.moment_arm.constant", 0.03)
    assert m.muscle("m4").path.crossing("S").signed_moment_arm(0.0) == pytest.approx(0.03)


def test_set_vector_component(upper):
    m = set_parameter(upper, "joints.E.at[0]", "300 mm")
    assert m.joint("E").at == pytest.approx((0.3, 0.0))
    m = set_parameter(upper, "segments.S2.com", ["250 mm", "0 mm"])
    assert m.segment("S2").com == pytest.approx((0.25, 0.0))


def test_set_optional_key_that_takes_its_default(upper):
    m = set_parameter(upper, "muscles.m1.stress_max", "0.5 MPa")
    assert m.muscle("m1").stress_max == pytest.approx(5e5)
    assert m.muscle("m2").stress_max == pytest.approx(7.5e5)


def test_set_model_level(upper):
    m = set_parameter(upper, "model.stress_max", "1 MPa")
    assert all(x.stress_max == pytest.approx(1e6) for x in m.muscles)
    assert set_parameter(upper, "model.gravity", 0).gravity == 0.0


@pytest.mark.parametrize(
    ("key", "value", "err_key", "phrase"),
    [
        ("segments.S11.mass", 1.0, "key", "did you mean 'S1'"),
        ("segments.S1.mas", 1.0, "key", "did you mean 'mass'"),
        ("segments.S1.com[2]", 0.0, "key", "no 'segments.S1.com[2]'"),
        ("segments.S1.mass[0]", 0.0, "key", "no 'segments.S1.mass[0]'"),
        ("segments..mass", 0.0, "key", "malformed"),
        ("segments.S1.com[x]", 0.0, "key", "malformed"),
        ("muscles.m4.path.joints.E.moment_arm.coefficients[4]", 0.0, "key", "no "),
        ("segments.S1.mass", "3.2 m", "segments.S1.mass", "expected a mass"),
        ("segments.S1.mass", "-3.2 kg", "segments.S1.mass", "positive"),
        ("segments.S1.mass", [3.2], "segments.S1.mass", "expected a mass"),
        ("muscles.m1.pcsa", "150 mm", "muscles.m1.pcsa", "expected a area"),
        (
            "muscles.m4.path.joints.E.moment_arm.coefficients[0]",
            "1 mm/deg^2",
            "muscles.m4.path.joints.E.moment_arm.coefficients[0]",
            "per angle^3",
        ),
        ("model.stress_min", "0.9 MPa", "model.stress_min", "exceeds"),
        ("joints.E.parent", "S2", "joints.E.child", "itself"),
    ],
)
def test_set_parameter_errors(upper, key, value, err_key, phrase):
    with pytest.raises(ModelError) as info:
        set_parameter(upper, key, value)
    assert info.value.key == err_key, str(info.value)
    assert phrase in info.value.message


# --- scale ---------------------------------------------------------------------------------
def test_scale_global(upper):
    chi_l, chi_m = 1.1, 1.3
    s = scale_model(upper, length=chi_l, mass=chi_m)
    for a, b in zip(upper.segments, s.segments, strict=True):
        assert b.length == pytest.approx(a.length * chi_l)
        assert b.com == pytest.approx((a.com[0] * chi_l, a.com[1] * chi_l))
        assert b.mass == pytest.approx(a.mass * chi_m)
        assert b.inertia == pytest.approx(a.inertia * chi_m * chi_l**2)  # χ_I = χ_m χ_L²
    assert s.joint("E").at == pytest.approx((0.311 * chi_l, 0.0))
    for a, b in zip(upper.muscles, s.muscles, strict=True):
        assert b.pcsa == a.pcsa  # PCSA unchanged
        assert b.path.origin.at == pytest.approx(
            (a.path.origin.at[0] * chi_l, a.path.origin.at[1] * chi_l)
        )
        for c in a.path.crossings:
            for theta in (0.0, 1.0, 2.0):
                assert b.path.crossing(c.joint).signed_moment_arm(theta) == pytest.approx(
                    chi_l * c.signed_moment_arm(theta)
                )


def test_scale_per_segment(upper):
    s = scale_model(upper, length={"S2": 1.2}, mass={"S1": 0.9})
    s1, s2 = s.segment("S1"), s.segment("S2")
    assert s1.length == pytest.approx(0.311) and s1.mass == pytest.approx(3.2 * 0.9)
    assert s1.inertia == pytest.approx(0.035 * 0.9)
    assert s2.length == pytest.approx(0.295 * 1.2) and s2.mass == pytest.approx(5.2)
    assert s2.com == pytest.approx((0.256 * 1.2, -0.005 * 1.2))
    assert s2.inertia == pytest.approx(0.022 * 1.44)
    assert s.joint("E").at == pytest.approx((0.311, 0.0))  # on S1, not scaled
    m4 = s.muscle("m4").path
    assert m4.origin.at == pytest.approx((0.030, 0.020))  # on the support, not scaled
    assert m4.crossing("S").signed_moment_arm(0.0) == pytest.approx(0.025)  # child S1
    old = upper.muscle("m4").path.crossing("E")
    for theta in (0.3, 1.5):
        assert m4.crossing("E").signed_moment_arm(theta) == pytest.approx(
            1.2 * old.signed_moment_arm(theta)
        )
    assert s.muscle("m1").path.origin.at == pytest.approx((0.2, 0.01))


def test_scale_points_paths():
    oi = load_model(UPPER_OI)
    # (factors that keep every effective path constructible: χ_L(S1) scales the shoulder
    # moment arms of m4, m5 while their origins on the support keep their place)
    s = scale_model(oi, length={"S1": 1.2, "S2": 0.8})
    assert s.muscle("m6").path.points[0].at == pytest.approx((0.144, 0.0))
    assert s.muscle("m6").path.points[1].at == pytest.approx((-0.02, 0.0))
    assert s.muscle("m5").path.points[0].at == pytest.approx((0.0, -0.03))


def test_scale_point_masses_and_loads():
    text = UPPER.read_text(encoding="utf-8") + (
        '\n[[point_masses]]\nbody = "S2"\nmass = "2.5 kg"\nat = ["0.3 m", "0 m"]\n'
        '\n[[loads]]\nbody = "S2"\nat = ["0.2 m", "0 m"]\nforce = ["0 N", "-10 N"]\n'
    )
    from symbio.model import loads_model

    m = loads_model(text)
    s = scale_model(m, length=2.0, mass=3.0)
    assert s.point_masses[0].mass == pytest.approx(7.5)
    assert s.point_masses[0].at == pytest.approx((0.6, 0.0))
    assert s.loads[0].at == pytest.approx((0.4, 0.0))
    assert s.loads[0].force == pytest.approx((0.0, -10.0))


def test_scale_explicit_inertia(upper):
    s = scale_model(upper, length=2.0, mass=2.0, inertia={"S1": 3.0})
    assert s.segment("S1").inertia == pytest.approx(0.035 * 3.0)
    assert s.segment("S2").inertia == pytest.approx(0.022)


def test_scale_identity(upper):
    assert scale_model(upper) == upper
    assert content_hash(scale_model(upper)) == content_hash(upper)


@pytest.mark.parametrize(
    ("kwargs", "key", "phrase"),
    [
        ({"length": {"S3": 1.1}}, "length.S3", "unknown segment 'S3'"),
        ({"mass": {"S0": 1.1}}, "mass.S0", "unknown segment"),
        ({"length": 0.0}, "length", "positive"),
        ({"mass": -1.0}, "mass", "positive"),
        ({"inertia": {"S1": math.inf}}, "inertia", "positive"),
        ({"length": "1.1"}, "length", "positive scale factor"),
        ({"mass": True}, "mass", "positive scale factor"),
        ({"length": {"S1": [1]}}, "length", "positive scale factor"),
        ({"length": 1e200}, "inertia", "χ_m·χ_L²"),
    ],
)
def test_scale_errors(upper, kwargs, key, phrase):
    with pytest.raises(ModelError) as info:
        scale_model(upper, **kwargs)
    assert info.value.key == key, str(info.value)
    assert phrase in info.value.message


# --- inputs are never changed --------------------------------------------------------------
def test_inputs_unchanged(upper, pristine):
    split_muscle(upper, "m4", pcsa="copy")
    replace_path(upper, "m6", OI_M6)
    set_parameter(upper, "segments.S1.mass", "4 kg")
    scale_model(upper, 1.5, 2.0)
    rename(upper, "x")
    for op in (
        lambda: split_muscle(upper, "m4", 1),
        lambda: set_parameter(upper, "segments.S1.mass", "4 m"),
    ):
        with pytest.raises(ModelError):
            op()
    assert upper == pristine
    assert upper.name == "upper_limb"
    assert content_hash(upper) == content_hash(pristine)
    assert model_to_document(upper) == model_to_document(pristine)


def test_models_are_frozen(upper):
    with pytest.raises(dataclasses.FrozenInstanceError):
        upper.name = "x"  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        upper.segments[0].mass = 1.0  # type: ignore[misc]


def test_rename(upper):
    r = rename(upper, "other")
    assert r.name == "other" and r.segments == upper.segments
    with pytest.raises(ModelError) as info:
        rename(upper, "  ")
    assert info.value.key == "model.name"
