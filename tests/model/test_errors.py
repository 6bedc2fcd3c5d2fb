"""One test per kind of malformed model file: each gives one ModelError naming the file,
the key path, the line (where one applies) and what was expected; `symbio check` exits 2
with that message and no traceback."""

from __future__ import annotations

import pytest

from symbio.model import ModelError, load_model, loads_model

from ._util import (
    UPPER,
    assert_cli_error,
    edit,
    line_of,
    model_error,
    upper_text,
    write,
)

BASE = upper_text()
M4_S = '[muscles.m4.path.joints.S]\naction = "flexor"\nmoment_arm = "25 mm"\n'

# A minimal valid two-segment model, for errors that are easier to set up from scratch.
MINIMAL = """\
[model]
name = "two_links"

[support]
name = "S0"

[segments.A]
mass = "1 kg"
length = "0.3 m"
com = ["0.15 m", "0 m"]
inertia = "0.01 kg m^2"

[segments.B]
mass = "1 kg"
length = "0.3 m"
com = ["0.15 m", "0 m"]
inertia = "0.01 kg m^2"

[joints.J1]
parent = "S0"
child = "A"

[joints.J2]
parent = "A"
child = "B"

[muscles.f]
pcsa = "100 mm^2"
[muscles.f.path]
type = "points"
origin = { body = "S0", at = ["20 mm", "0 mm"] }
insertion = { body = "B", at = ["30 mm", "10 mm"] }
"""


def test_the_fixtures_are_valid(tmp_path):
    load_model(write(tmp_path, BASE))
    load_model(write(tmp_path, MINIMAL, "minimal.toml"))


# --- TOML syntax ---------------------------------------------------------------------------
def test_bad_toml_names_the_line(tmp_path):
    text = edit(BASE, 'mass = "3.2 kg"', 'mass = "3.2 kg')
    path = write(tmp_path, text)
    line = line_of(text, 'mass = "3.2 kg')
    model_error(path, "", line, "invalid TOML")
    assert_cli_error(path, "invalid TOML", f"line {line}")


def test_bad_toml_value(tmp_path):
    text = edit(BASE, 'length = "0.311 m"', "length = 0.311 m")
    path = write(tmp_path, text)
    model_error(path, "", line_of(text, "length = 0.311 m"), "invalid TOML")


def test_duplicate_table_is_rejected_by_the_parser(tmp_path):
    text = edit(BASE, "[segments.S2]", "[segments.S1]")
    path = write(tmp_path, text)
    model_error(path, "", line_of(text, "[segments.S1]", 2), "invalid TOML", "twice")


def test_duplicate_key_is_rejected_by_the_parser(tmp_path):
    text = edit(BASE, 'mass = "5.2 kg"', 'mass = "5.2 kg"\nmass = "5.3 kg"')
    path = write(tmp_path, text)
    model_error(path, "", line_of(text, 'mass = "5.3 kg"'), "invalid TOML")


def test_deeply_nested_toml_is_a_model_error(tmp_path):
    path = write(tmp_path, BASE + "\nextra = " + "[" * 3000 + "]" * 3000 + "\n")
    err = model_error(path, "", None, "nested too deeply")
    assert "Traceback" not in str(err)


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(BASE.encode("utf-8").replace("φ".encode(), b"\xe9"))
    model_error(path, "", None, "cannot read")


# --- unknown keys --------------------------------------------------------------------------
def test_misspelt_required_key_suggests_it(tmp_path):
    text = edit(BASE, 'mass = "3.2 kg"', 'mas = "3.2 kg"')
    path = write(tmp_path, text)
    model_error(path, "segments.S1.mas", line_of(text, "mas = "), "did you mean 'mass'")
    assert_cli_error(path, "segments.S1.mas", "did you mean 'mass'")


def test_misspelt_optional_key_suggests_it(tmp_path):
    text = edit(BASE, 'pcsa = "150 mm^2"', 'pcsa = "150 mm^2"\nstress_mx = "0.5 MPa"')
    path = write(tmp_path, text)
    model_error(
        path, "muscles.m1.stress_mx", line_of(text, "stress_mx"), "did you mean 'stress_max'"
    )


def test_unknown_key_lists_the_allowed_ones(tmp_path):
    text = edit(BASE, 'inertia = "0.022 kg m^2"', 'inertia = "0.022 kg m^2"\ncolour = "red"')
    path = write(tmp_path, text)
    err = model_error(path, "segments.S2.colour", line_of(text, "colour"), "unknown key")
    for allowed in ("mass", "length", "com", "inertia"):
        assert allowed in err.message


def test_misspelt_top_level_table(tmp_path):
    text = BASE.replace("[segments.", "[segment.")
    path = write(tmp_path, text)
    model_error(path, "segment", line_of(text, "[segment.S1]"), "did you mean 'segments'")


def test_unknown_key_inside_inline_table(tmp_path):
    text = edit(
        BASE,
        'origin = { body = "S1", at = ["200 mm", "10 mm"] }',
        'origin = { body = "S1", at = ["200 mm", "10 mm"], side = "left" }',
    )
    path = write(tmp_path, text)
    model_error(
        path, "muscles.m1.path.origin.side", line_of(text, 'side = "left"'), "unknown key 'side'"
    )


# --- missing fields ------------------------------------------------------------------------
def test_missing_field(tmp_path):
    text = edit(BASE, 'inertia = "0.022 kg m^2"\n', "")
    path = write(tmp_path, text)
    model_error(path, "segments.S2.inertia", line_of(text, "[segments.S2]"), "missing", "inertia")
    assert_cli_error(path, "segments.S2.inertia", "missing")


def test_missing_table(tmp_path):
    text = edit(MINIMAL, '[support]\nname = "S0"\n', "")
    path = write(tmp_path, text)
    model_error(path, "support", None, "missing")


def test_missing_path_type(tmp_path):
    text = edit(MINIMAL, 'type = "points"\n', "")
    path = write(tmp_path, text)
    model_error(path, "muscles.f.path.type", line_of(text, "[muscles.f.path]"), "missing")


# --- wrong types ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ('length = "0.311 m"', "length = true", "segments.S1.length", "expected a length"),
        ('parent = "S0"', "parent = 0", "joints.S.parent", "expected a string, got an integer"),
        (
            'com = ["0.184 m", "-0.016 m"]',
            'com = "0.184 m"',
            "segments.S1.com",
            "expected a pair",
        ),
        (
            'com = ["0.184 m", "-0.016 m"]',
            'com = ["0.184 m", "-0.016 m", "0 m"]',
            "segments.S1.com",
            "got 3 items",
        ),
        (
            'com = ["0.184 m", "-0.016 m"]',
            'com = ["0.184 m", [1]]',
            "segments.S1.com[1]",
            "expected a length",
        ),
        (
            '[muscles.m8.path.joints.S]\naction = "flexor"\nmoment_arm = "25 mm"\n',
            "joints = 3\n",
            "muscles.m8.path.joints",
            "expected a table",
        ),
        (
            M4_S,
            M4_S.replace('"flexor"', '"flex"'),
            "muscles.m4.path.joints.S.action",
            "did you mean 'flexor'",
        ),
        ('motion = "prescribed"', 'motion = "moving"', "support.motion", "'fixed', 'prescribed'"),
    ],
)
def test_wrong_type(tmp_path, old, new, key, expected):
    text = edit(BASE, old, new)
    path = write(tmp_path, text)
    bad = next(line for line in new.splitlines() if line not in old.splitlines())
    model_error(path, key, line_of(text, bad), expected)


def test_wrong_type_of_whole_table(tmp_path):
    text = edit(MINIMAL, '[joints.J2]\nparent = "A"\nchild = "B"\n', "")
    text = "joints = 3\n" + edit(text, '[joints.J1]\nparent = "S0"\nchild = "A"\n', "")
    path = write(tmp_path, text)
    err = model_error(path, "joints", line_of(text, "joints = 3"), "expected a table")
    assert "an integer" in err.message


# --- wrong dimension -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "key", "expected"),
    [
        ('mass = "3.2 kg"', 'mass = "3.2 m"', "segments.S1.mass", "expected a mass"),
        ('pcsa = "150 mm^2"', 'pcsa = "150 mm"', "muscles.m1.pcsa", "expected a area"),
        (
            'inertia = "0.035 kg m^2"',
            'inertia = "0.035 kg m"',
            "segments.S1.inertia",
            "expected a inertia",
        ),
        ('gravity = "9.81 m/s^2"', 'gravity = "9.81 N"', "model.gravity", "acceleration"),
        ('stress_max = "0.75 MPa"', 'stress_max = "0.75 MN"', "model.stress_max", "stress"),
        (
            'length = "0.311 m"',
            'length = "0.311 furlongs per fortnight"',
            "segments.S1.length",
            "length",
        ),
        ('length = "0.311 m"', 'length = "0.311 blorp"', "segments.S1.length", "cannot read"),
        ('S = "30 deg"', 'S = "30 mm"', "model.reference_posture.S", "angle"),
    ],
)
def test_wrong_dimension(tmp_path, old, new, key, expected):
    text = edit(BASE, old, new)
    path = write(tmp_path, text)
    model_error(path, key, line_of(text, new.split(" = ")[0].strip() + " ="), expected)


def test_wrong_dimension_of_a_moment_arm(tmp_path):
    text = edit(BASE, M4_S, M4_S.replace('"25 mm"', '"25 deg"'))
    path = write(tmp_path, text)
    model_error(
        path, "muscles.m4.path.joints.S.moment_arm", line_of(text, '"25 deg"'), "expected a length"
    )


def test_wrong_dimension_message_says_what_it_got(tmp_path):
    text = edit(BASE, 'mass = "3.2 kg"', 'mass = "3.2 m"')
    path = write(tmp_path, text)
    err = model_error(path, "segments.S1.mass", line_of(text, '"3.2 m"'), "expected a mass")
    assert "[length]" in err.message and "kg" in err.message
    assert_cli_error(path, "segments.S1.mass", f"line {line_of(text, '3.2 m')}", "expected a mass")


def test_wrong_unit_of_polynomial_coefficients(tmp_path):
    old = 'moment_arm = { variable = "included_angle", variable_unit = "deg", unit = "mm", '
    old += "coefficients = [5.864e-05"
    new = old.replace('unit = "mm"', 'unit = "kg"')
    text = edit(BASE, old, new)
    path = write(tmp_path, text)
    model_error(path, "muscles.m1.path.joints.E.moment_arm.unit", line_of(text, '"kg"'), "length")


def test_huge_integer(tmp_path):
    text = edit(BASE, 'mass = "3.2 kg"', "mass = 1" + "0" * 400)
    path = write(tmp_path, text)
    model_error(path, "segments.S1.mass", line_of(text, "mass = 1000"), "finite")


# --- non-positive values -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ('mass = "3.2 kg"', 'mass = "0 kg"', "segments.S1.mass"),
        ('mass = "5.2 kg"', "mass = -5.2", "segments.S2.mass"),
        ('length = "0.311 m"', 'length = "-311 mm"', "segments.S1.length"),
        ('length = "0.295 m"', "length = 0", "segments.S2.length"),
        ('inertia = "0.035 kg m^2"', 'inertia = "0 kg m^2"', "segments.S1.inertia"),
        ('inertia = "0.022 kg m^2"', 'inertia = "-220 kg cm^2"', "segments.S2.inertia"),
        ('pcsa = "150 mm^2"', 'pcsa = "0 mm^2"', "muscles.m1.pcsa"),
        ('pcsa = "900 mm^2"', 'pcsa = "-9 cm^2"', "muscles.m6.pcsa"),
        ('pcsa = "300 mm^2"', 'pcsa = "nan mm^2"', "muscles.m2.pcsa"),
    ],
)
def test_non_positive(tmp_path, old, new, key):
    text = edit(BASE, old, new)
    path = write(tmp_path, text)
    err = model_error(path, key, line_of(text, new))
    assert "expected a positive" in err.message or "finite" in err.message


def test_non_positive_point_mass(tmp_path):
    text = MINIMAL + '\n[[point_masses]]\nbody = "B"\nmass = "2 kg"\nat = ["0.3 m", "0 m"]\n'
    text += '\n[[point_masses]]\nbody = "B"\nmass = "0 kg"\nat = ["0.3 m", "0 m"]\n'
    path = write(tmp_path, text)
    load_model(write(tmp_path, text.replace('"0 kg"', '"1 kg"'), "ok.toml"))
    model_error(path, "point_masses[1].mass", line_of(text, 'mass = "0 kg"'), "positive")


def test_negative_stress(tmp_path):
    text = edit(BASE, 'stress_min = "0.01 MPa"', 'stress_min = "-0.01 MPa"')
    path = write(tmp_path, text)
    model_error(path, "model.stress_min", line_of(text, "stress_min"), "non-negative")


# --- references ----------------------------------------------------------------------------
def test_unknown_parent_body(tmp_path):
    text = edit(BASE, 'parent = "S1"', 'parent = "S3"')
    path = write(tmp_path, text)
    model_error(path, "joints.E.parent", line_of(text, 'parent = "S3"'), "unknown body 'S3'")
    assert_cli_error(path, "joints.E.parent", "unknown body 'S3'")


def test_support_as_child(tmp_path):
    text = edit(BASE, 'child = "S2"', 'child = "S0"')
    path = write(tmp_path, text)
    model_error(path, "joints.E.child", line_of(text, 'child = "S0"'), "support cannot be a child")


def test_joint_connecting_a_segment_to_itself(tmp_path):
    text = edit(BASE, 'child = "S2"', 'child = "S1"')
    path = write(tmp_path, text)
    # S1 now has two parent joints, or joins itself: either way it is joints.E.child
    model_error(path, "joints.E.child", line_of(text, 'child = "S1"', 2), "itself")


def test_unknown_body_in_muscle_point(tmp_path):
    text = edit(
        BASE,
        'origin = { body = "S1", at = ["200 mm", "10 mm"] }',
        'origin = { body = "S11", at = ["200 mm", "10 mm"] }',
    )
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m1.path.origin.body",
        line_of(text, '"S11"'),
        "unknown body 'S11'",
        "did you mean 'S1'",
    )
    assert_cli_error(path, "muscles.m1.path.origin.body", "unknown body 'S11'")


def test_unknown_body_in_via_point(tmp_path):
    text = edit(
        MINIMAL,
        'insertion = { body = "B"',
        'via = [{ body = "A", at = ["1 mm", "0 mm"] }, { body = "C", at = ["0 m", "0 m"] }]\n'
        'insertion = { body = "B"',
    )
    path = write(tmp_path, text)
    model_error(path, "muscles.f.path.via[1].body", line_of(text, "via = "), "unknown body 'C'")


def test_unknown_joint_in_reference_posture(tmp_path):
    text = edit(BASE, 'E = "90 deg" }', 'W = "90 deg" }')
    path = write(tmp_path, text)
    model_error(
        path, "model.reference_posture.W", line_of(text, "reference_posture"), "unknown joint 'W'"
    )


def test_point_mass_on_unknown_segment(tmp_path):
    text = MINIMAL + '\n[[loads]]\nbody = "Q"\nat = ["0.3 m", "0 m"]\nforce = ["0 N", "-1 N"]\n'
    path = write(tmp_path, text)
    model_error(path, "loads[0].body", line_of(text, 'body = "Q"'), "unknown segment 'Q'")


# --- duplicate names -----------------------------------------------------------------------
def test_segment_named_like_the_support(tmp_path):
    text = BASE.replace("[segments.S2]", "[segments.S0]")
    path = write(tmp_path, text)
    model_error(path, "segments.S0", line_of(text, "[segments.S0]"), "duplicate", "support")
    assert_cli_error(path, "segments.S0", "duplicate")


def test_muscle_named_like_a_body(tmp_path):
    text = BASE.replace("muscles.m3", "muscles.S1")
    path = write(tmp_path, text)
    model_error(path, "muscles.S1", line_of(text, "[muscles.S1]"), "duplicate name 'S1'")


def test_support_named_like_a_segment(tmp_path):
    text = edit(MINIMAL, 'name = "S0"', 'name = "A"').replace('"S0"', '"A"')
    path = write(tmp_path, text)
    model_error(path, "segments.A", line_of(text, "[segments.A]"), "duplicate")


# --- topology ------------------------------------------------------------------------------
def test_cycle(tmp_path):
    text = edit(BASE, 'parent = "S0"\nchild = "S1"', 'parent = "S2"\nchild = "S1"')
    path = write(tmp_path, text)
    model_error(path, "joints.S.parent", line_of(text, 'parent = "S2"'), "cycle", "support")
    assert_cli_error(path, "cycle")


def test_segment_without_joint(tmp_path):
    text = edit(MINIMAL, '[joints.J2]\nparent = "A"\nchild = "B"\n', "")
    path = write(tmp_path, text)
    model_error(path, "segments.B", line_of(text, "[segments.B]"), "not connected to the base")


def test_two_joints_with_the_same_child(tmp_path):
    text = edit(BASE, "[joints.E] ", '[joints.W]\nparent = "S0"\nchild = "S2"\n\n[joints.E] ')
    path = write(tmp_path, text)
    model_error(path, "joints.E.child", line_of(text, 'child = "S2"', 2), "already has parent")


def test_no_segments(tmp_path):
    path = write(tmp_path, '[support]\nname = "S0"\n[segments]\n[joints]\n')
    model_error(path, "segments", 3, "at least one segment")


# --- moment arms ---------------------------------------------------------------------------
M1_COEFFS = "coefficients = [5.864e-05, -2.500e-02, 2.831e+00, -2.760e+01]"


def test_polynomial_with_three_coefficients(tmp_path):
    text = edit(BASE, M1_COEFFS, "coefficients = [5.864e-05, -2.500e-02, 2.831e+00]")
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m1.path.joints.E.moment_arm.coefficients",
        line_of(text, "coefficients = [5.864e-05"),
        "needs 4 coefficients",
        "got 3",
    )
    assert_cli_error(path, "needs 4 coefficients")


def test_polynomial_degree_disagrees_with_coefficients(tmp_path):
    text = edit(BASE, M1_COEFFS, "degree = 2, " + M1_COEFFS)
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m1.path.joints.E.moment_arm.coefficients",
        line_of(text, "degree = 2"),
        "degree-2",
        "3 coefficients",
    )


def test_polynomial_with_explicit_degree_is_valid(tmp_path):
    # a quadratic that stays positive over the elbow range (30°..180° included angle)
    text = edit(BASE, M1_COEFFS, "degree = 2, coefficients = [-2.0e-03, 0.4, 10.0]")
    m = load_model(write(tmp_path, text))
    assert m.muscle("m1").path.crossing("E").moment_arm.degree == 2


def test_negative_constant_moment_arm(tmp_path):
    text = edit(BASE, M4_S, M4_S.replace('"25 mm"', '"-25 mm"'))
    path = write(tmp_path, text)
    model_error(
        path, "muscles.m4.path.joints.S.moment_arm", line_of(text, '"-25 mm"'), "non-negative"
    )


def test_effective_path_naming_a_joint_it_does_not_cross(tmp_path):
    text = BASE + '[muscles.m8.path.joints.E]\naction = "flexor"\nmoment_arm = "20 mm"\n'
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m8.path.joints.E",
        line_of(text, "[muscles.m8.path.joints.E]"),
        "does not cross joint 'E'",
    )


def test_effective_path_missing_a_joint_it_crosses(tmp_path):
    text = edit(BASE, '[muscles.m4.path.joints.S]\naction = "flexor"\nmoment_arm = "25 mm"\n', "")
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m4.path.joints",
        line_of(text, "[muscles.m4.path.joints.E]"),
        "give a moment arm and action for S",
    )


def test_effective_path_on_one_body(tmp_path):
    text = edit(
        BASE,
        '[muscles.m8.path]\ntype = "effective"\norigin = { body = "S0"',
        '[muscles.m8.path]\ntype = "effective"\norigin = { body = "S1"',
    )
    path = write(tmp_path, text)
    model_error(
        path,
        "muscles.m8.path.insertion",
        line_of(text, 'insertion = { body = "S1" }', 2),
        "crosses no joint",
    )


def test_points_path_on_one_body(tmp_path):
    text = edit(MINIMAL, 'origin = { body = "S0"', 'origin = { body = "B"')
    path = write(tmp_path, text)
    model_error(path, "muscles.f.path", line_of(text, "[muscles.f.path]"), "crosses no joint")


def test_points_path_with_coincident_points(tmp_path):
    text = edit(
        MINIMAL,
        'origin = { body = "S0", at = ["20 mm", "0 mm"] }',
        'origin = { body = "B", at = ["30 mm", "10 mm"] }',
    )
    path = write(tmp_path, text)
    model_error(path, "muscles.f.path", line_of(text, "[muscles.f.path]"), "coincide")


# --- stress bounds -------------------------------------------------------------------------
def test_model_stress_min_above_stress_max(tmp_path):
    text = edit(BASE, 'stress_min = "0.01 MPa"', 'stress_min = "0.8 MPa"')
    path = write(tmp_path, text)
    model_error(path, "model.stress_min", line_of(text, "stress_min"), "exceeds")
    assert_cli_error(path, "model.stress_min", "exceeds")


def test_muscle_stress_min_above_model_stress_max(tmp_path):
    text = edit(
        BASE,
        'pcsa = "500 mm^2"\n[muscles.m3.path]',
        'pcsa = "500 mm^2"\nstress_min = "0.8 MPa"\n[muscles.m3.path]',
    )
    path = write(tmp_path, text)
    model_error(path, "muscles.m3.stress_min", line_of(text, '"0.8 MPa"'), "exceeds")


def test_muscle_stress_min_above_its_stress_max(tmp_path):
    text = edit(
        BASE,
        'pcsa = "900 mm^2"',
        'pcsa = "900 mm^2"\nstress_min = "0.3 MPa"\nstress_max = "200 kPa"',
    )
    path = write(tmp_path, text)
    model_error(path, "muscles.m6.stress_min", line_of(text, '"0.3 MPa"'), "exceeds")


def test_muscle_stress_bounds_of_its_own_are_valid(tmp_path):
    text = edit(
        BASE,
        'pcsa = "900 mm^2"',
        'pcsa = "900 mm^2"\nstress_min = "0.1 MPa"\nstress_max = "200 kPa"',
    )
    m = load_model(write(tmp_path, text))
    assert (m.muscle("m6").stress_min, m.muscle("m6").stress_max) == (1e5, 2e5)
    assert (m.muscle("m5").stress_min, m.muscle("m5").stress_max) == (1e4, 7.5e5)


# --- variants ------------------------------------------------------------------------------
def variant(base: str, body: str) -> str:
    return f'base = "{base}"\n\n[model]\nname = "v"\n{body}'


SPLIT = '\n[[changes]]\nop = "split"\nmuscle = "{m}"\ninto = 2\n'
REPLACE = """
[[changes]]
op = "replace_path"
muscle = "{m}"
[changes.path]
type = "points"
origin = {{ body = "S1", at = ["120 mm", "0 mm"] }}
insertion = {{ body = "S2", at = ["-25 mm", "0 mm"] }}
"""


def test_variant_split_of_a_missing_muscle(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m42"))
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].muscle", line_of(text, 'muscle = "m42"'), "no muscle 'm42'")
    assert_cli_error(path, "changes[0].muscle", "no muscle 'm42'")


def test_variant_replace_path_of_a_missing_muscle_in_a_later_change(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + REPLACE.format(m="m42"))
    path = write(tmp_path, text, "variant.toml")
    err = model_error(path, "changes[1].muscle", line_of(text, 'muscle = "m42"'), "no muscle 'm42'")
    assert "m4a" in err.message  # it lists the muscles the model has at that point


def test_variant_names_a_muscle_removed_by_an_earlier_split(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + REPLACE.format(m="m4"))
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[1].muscle", line_of(text, 'muscle = "m4"', 2), "no muscle 'm4'")


def test_variant_bad_path_points_to_the_line_in_the_change(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + REPLACE.format(m="m6"))
    text = edit(text, 'insertion = { body = "S2"', 'insertion = { body = "S7"')
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[1].path.insertion.body", line_of(text, '"S7"'), "unknown body 'S7'")


def test_variant_with_missing_base(tmp_path):
    text = variant("no_such_model.toml", SPLIT.format(m="m4"))
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "base", 1, "'no_such_model.toml' does not exist")
    assert_cli_error(path, "does not exist")


def test_variant_with_directory_as_base(tmp_path):
    path = write(tmp_path, variant(".", ""), "variant.toml")
    model_error(path, "base", 1, "directory")


def test_variant_of_a_broken_base_names_the_base_file(tmp_path):
    base_text = edit(BASE, 'mass = "3.2 kg"', 'mass = "3.2 m"')
    base = write(tmp_path, base_text, "base.toml")
    path = write(tmp_path, "\n\n\n" + variant("base.toml", SPLIT.format(m="m4")), "variant.toml")
    model_error(path, "segments.S1.mass", line_of(base_text, "3.2 m"), "mass", file=base)


def test_variant_loop(tmp_path):
    write(tmp_path, variant("b.toml", ""), "a.toml")
    b = write(tmp_path, variant("a.toml", ""), "b.toml")
    with pytest.raises(ModelError) as info:
        load_model(b)
    assert "loop" in info.value.message and info.value.key == "base"


def test_variant_unknown_operation(tmp_path):
    text = variant(UPPER.as_posix(), '[[changes]]\nop = "spilt"\nmuscle = "m4"\n')
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].op", line_of(text, "spilt"), "did you mean 'split'")


def test_variant_unknown_key_in_change(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + "parts = 3\n")
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].parts", line_of(text, "parts"), "unknown key 'parts'")


def test_variant_split_with_bad_pcsa(tmp_path):
    for bad in ("2", '"halve"', '["a", "b"]', "[0.3, 0.3]", "{ a = 1 }"):
        text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + f"pcsa = {bad}\n")
        path = write(tmp_path, text, "variant.toml")
        model_error(path, "changes[0].pcsa", line_of(text, "pcsa = "), "expected")


def test_variant_split_into_too_many(tmp_path):
    text = variant(UPPER.as_posix(), SPLIT.format(m="m4").replace("into = 2", "into = 10000000"))
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].into", line_of(text, "into = "), "≤")


def test_variant_split_with_bad_names(tmp_path):
    for bad in ('"ab"', "[1, 2]", '["x"]', '["x", "x"]', "[{}, {}]", '["S1", "x"]', '["m5", "x"]'):
        text = variant(UPPER.as_posix(), SPLIT.format(m="m4") + f"names = {bad}\n")
        path = write(tmp_path, text, "variant.toml")
        model_error(path, "changes[0].names", line_of(text, "names = "))


def test_variant_set_with_wrong_dimension(tmp_path):
    body = '[[changes]]\nop = "set"\nkey = "segments.S1.mass"\nvalue = "3 m"\n'
    text = variant(UPPER.as_posix(), body)
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].value", line_of(text, "value ="), "segments.S1.mass", "mass")


def test_variant_set_unknown_key(tmp_path):
    body = '[[changes]]\nop = "set"\nkey = "segments.S1.mas"\nvalue = "3 kg"\n'
    text = variant(UPPER.as_posix(), body)
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "changes[0].key", line_of(text, "key ="), "did you mean 'mass'")


def test_variant_scale_overflow(tmp_path):
    body = '[[changes]]\nop = "scale"\nlength = 1e200\n'
    path = write(tmp_path, variant(UPPER.as_posix(), body), "variant.toml")
    with pytest.raises(ModelError) as info:
        load_model(path)
    assert info.value.key.startswith("changes[0]")


def test_variant_may_not_hold_model_tables(tmp_path):
    text = variant(UPPER.as_posix(), "") + '\n[segments.S1]\nmass = "3 kg"\n'
    path = write(tmp_path, text, "variant.toml")
    model_error(path, "segments", line_of(text, "[segments.S1]"), "unknown key 'segments'")


# --- files ---------------------------------------------------------------------------------
def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    model_error(path, "", None, "no such file")


def test_directory(tmp_path):
    model_error(tmp_path, "", None, "directory")


def test_loads_model_names_its_file():
    with pytest.raises(ModelError) as info:
        loads_model("[model]\n", file="inline.toml")
    assert str(info.value).startswith("inline.toml: support: ")
