"""Motion files in other tools' names (issue 12): a joint declares the names its angle goes
by (``coordinates``, with sign and offset: θ = sign · value + offset), and ``--map``
gives one-off names on the command line."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from symbio.model import ModelError, loads_model, model_to_document
from symbio.motion import MotionError, load_motion, save_trajectory
from symbio.motion.formats.angles import parse_map
from tests.motion._util import UPPER

NAMES = '''coordinates = ["shoulder_flex"]'''
ELBOW = '''coordinates = [{ name = "elbow_ext", sign = -1, offset = "150 deg" }]'''


def _model(shoulder: str = NAMES, elbow: str = ELBOW):
    text = UPPER.read_text(encoding="utf-8")
    text = text.replace('[joints.S]                         # shoulder: trunk → arm, at the '
                        'support origin\n', f"[joints.S]\n{shoulder}\n")
    text = text.replace('[joints.E]                         # elbow: at the distal end of the '
                        'arm (ξ = l₁, η = 0)\n', f"[joints.E]\n{elbow}\n")
    assert shoulder in text and elbow in text
    return loads_model(text)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The same motion in symbio's names (S, E) and in other names: shoulder_flex = θ_S,
    elbow_ext = 150° − θ_E (an extension angle)."""
    folder = tmp_path_factory.mktemp("names")
    model = _model()
    traj = load_motion(model, "synthetic", frames=60, resample=1, output="samples")
    ours = folder / "ours.mot"
    save_trajectory(ours, traj)
    lines = ours.read_text().splitlines()
    k = lines.index("endheader") + 1
    assert lines[k].split("\t")[:3] == ["time", "S", "E"]
    rows = []
    for line in lines[k + 1:]:
        v = line.split("\t")
        v[2] = repr(150.0 - float(v[2]))  # degrees in the file
        rows.append("\t".join(v))
    other = folder / "other.mot"
    other.write_text("\n".join(
        [*lines[:k], "\t".join(["time", "shoulder_flex", "elbow_ext", *lines[k].split("\t")[3:]]),
         *rows]) + "\n")
    return model, ours, other


def test_declared_names_read_with_their_sign_and_offset(files):
    model, ours, other = files
    a = load_motion(model, ours, resample=1, output="samples")
    b = load_motion(model, other, resample=1, output="samples")
    np.testing.assert_allclose(b.theta, a.theta, rtol=0, atol=1e-12)


def test_names_survive_a_round_trip_of_the_document():
    model = _model()
    doc = model_to_document(model)
    assert doc["joints"]["S"]["coordinates"] == ["shoulder_flex"]
    elbow = doc["joints"]["E"]["coordinates"][0]
    assert elbow["name"] == "elbow_ext" and elbow["sign"] == -1
    assert elbow["offset"] == pytest.approx(math.radians(150))
    e = next(j for j in model.joints if j.name == "E").coordinates[0]
    assert e.to_theta(np.array([0.0])) == pytest.approx(math.radians(150))


@pytest.mark.parametrize(
    "elbow,phrase",
    [
        ('coordinates = [{ name = "x", sign = 2 }]', "joints.E.coordinates[0].sign"),
        ('coordinates = [{ name = "x", sign = true }]', "expected 1 or -1"),
        ('coordinates = [{ name = "x", offset = "1 m" }]', "joints.E.coordinates[0].offset"),
        ('coordinates = [{ name = "x", scale = 2 }]', "unknown key 'scale'"),
        ('coordinates = ["elbow-flexion"]', "invalid coordinate name"),
        ('coordinates = ["shoulder_flex"]', "given to joints 'S' and 'E'"),
        ('coordinates = ["S1"]', "the name of a joint or segment"),
        ('coordinates = ["S"]', "the name of a joint or segment"),
        ('coordinates = "elbow"', "expected an array"),
    ],
)
def test_bad_names_are_model_errors(elbow, phrase):
    with pytest.raises(ModelError, match=re_escape(phrase)):
        _model(elbow=elbow)


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_two_columns_for_one_joint_are_an_error(files, tmp_path):
    model, ours, _ = files
    lines = ours.read_text().splitlines()
    k = lines.index("endheader") + 1
    both = tmp_path / "both.mot"
    both.write_text("\n".join(
        [*[s.replace("nColumns=5", "nColumns=6") for s in lines[:k]], lines[k] + "\telbow_ext",
         *[r + "\t10" for r in lines[k + 1:]]]) + "\n")
    with pytest.raises(MotionError, match="columns 'E' and 'elbow_ext' both give the angle"):
        load_motion(model, both)


def test_parse_map():
    name, (joint, c) = parse_map("ankle_angle_r=ankle:-1:90")
    assert (name, joint, c.sign) == ("ankle_angle_r", "ankle", -1.0)
    assert c.offset == pytest.approx(math.pi / 2)
    assert parse_map("a=b")[1][1].sign == 1.0
    for bad in ("a", "=b", "a=", "a=b:2", "a=b:1:x", "a=b:1:2:3", "a=b:1:inf"):
        with pytest.raises(ValueError, match="expected NAME=JOINT"):
            parse_map(bad)


def test_map_on_the_command_line(files, tmp_path):
    _, ours, other = files

    def solve(*args):
        return subprocess.run(
            [sys.executable, "-m", "symbio.cli", "solve", str(UPPER), "-q", *args],
            capture_output=True, text=True,
        )

    plain = solve("--motion", str(other))
    assert plain.returncode == 2 and "--map NAME=JOINT" in plain.stderr
    mapped = solve("--motion", str(other), "--map", "shoulder_flex=S",
                   "--map", "elbow_ext=E:-1:150", "-o", str(tmp_path / "m.csv"))
    assert mapped.returncode == 0, mapped.stderr
    ref = solve("--motion", str(ours), "-o", str(tmp_path / "r.csv"))
    assert ref.returncode == 0
    a = np.loadtxt(tmp_path / "m.csv", delimiter=",", skiprows=1, usecols=range(2, 12))
    b = np.loadtxt(tmp_path / "r.csv", delimiter=",", skiprows=1, usecols=range(2, 12))
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9)
    bad = solve("--motion", str(other), "--map", "elbow_ext=X")
    assert bad.returncode == 2 and "no joint 'X'" in bad.stderr


def _table_file(tmp_path, cols: dict[str, np.ndarray], t: np.ndarray, degrees: bool = True):
    path = tmp_path / "m.csv"
    lines = [f"# inDegrees={'yes' if degrees else 'no'}", ",".join(["time", *cols])]
    lines += [",".join([repr(float(t[k])), *(repr(float(v[k])) for v in cols.values())])
              for k in range(t.size)]
    path.write_text("\n".join(lines) + "\n")
    return path


def _flexion(n=40):
    t = np.linspace(0, 1, n)
    return t, 10 + 20 * t, 30 + 60 * t  # θ_S, θ_E [deg]


def test_every_way_of_naming_one_joint_twice_is_an_error(tmp_path):
    """An alias, the joint's name and OpenSim's /jointset/ form: whichever two meet."""
    from symbio.model import Coordinate

    t, s, e = _flexion()
    model = _model()
    for cols in ({"S": s, "E": e, "/jointset/E/E/value": e},
                 {"shoulder_flex": s, "/jointset/S/S/value": s, "E": e},
                 {"S": s, "elbow_x": e - 20, "/jointset/E/E/value": e}):
        path = _table_file(tmp_path, cols, t)
        names = {"elbow_x": ("E", Coordinate("elbow_x", 1.0, math.radians(20)))}
        with pytest.raises(MotionError, match="both give the angle of joint"):
            load_motion(model, path, names=names)


def test_a_joint_may_go_by_its_own_name_with_a_sign(tmp_path):
    from symbio.model import Coordinate

    t, s, e = _flexion()
    path = _table_file(tmp_path, {"S": s, "E": -e}, t)
    flipped = load_motion(_model(), path, resample=1, output="samples",
                          names={"E": ("E", Coordinate("E", -1.0, 0.0))})
    np.testing.assert_allclose(np.degrees(flipped.theta[:, 1]), e, atol=1e-9)


def test_ignored_columns_and_whole_opensim_columns(tmp_path):
    from symbio.model import Coordinate

    t, s, e = _flexion()
    path = _table_file(tmp_path, {"S": s, "E": e + 5, "/jointset/el/elbow_x/value": e}, t)
    names = {"/jointset/el/elbow_x/value": ("E", Coordinate("elbow_x"))}
    got = load_motion(_model(), path, resample=1, output="samples", ignore=("E",),
                      names=names)
    np.testing.assert_allclose(np.degrees(got.theta[:, 1]), e, atol=1e-9)


def test_the_unit_check_sees_the_values_as_the_file_wrote_them(tmp_path):
    """Radians in a file that says degrees are caught even when an offset would lift
    them beyond ±π."""
    from symbio.model import Coordinate

    t, s, e = _flexion()
    path = _table_file(tmp_path, {"S": np.radians(s), "elbow_x": np.radians(e)}, t)
    names = {"elbow_x": ("E", Coordinate("elbow_x", 1.0, math.radians(10)))}
    with pytest.raises(MotionError, match="look like radians"):
        load_motion(_model(), path, names=names)


def test_an_offset_is_an_angle_within_a_turn():
    with pytest.raises(ModelError, match="within ±360 deg"):
        _model(elbow='coordinates = [{ name = "x", offset = 90 }]')  # 90 rad, not 90°


@pytest.mark.parametrize(
    "support,phrase",
    [
        ('coordinates = ["trunk_tx", "shoulder_flex"]',
         "'shoulder_flex' is given to the support (y) and joint 'S'"),
        ('coordinates = ["S1", "trunk_ty"]', "support coordinate 'S1' is the name of a joint"),
        ('coordinates = ["trunk_tx", "E"]', "support coordinate 'E' is the name of a joint"),
    ],
)
def test_support_coordinates_name_one_column_each(support, phrase):
    """The support's x/y columns cannot share a name with a joint's coordinate, a joint or a
    segment: one column would feed two things."""
    text = UPPER.read_text(encoding="utf-8").replace(
        'position = ["0 m", "0 m"]          # nominal shoulder position\n',
        f'position = ["0 m", "0 m"]\n{support}\n')
    text = text.replace('[joints.S]                         # shoulder: trunk → arm, at the '
                        'support origin\n', f"[joints.S]\n{NAMES}\n")
    assert support in text
    with pytest.raises(ModelError, match=re_escape(phrase)):
        loads_model(text)
    ok = text.replace(support, 'coordinates = ["trunk_tx", "trunk_ty"]')
    assert loads_model(ok).support.coordinates == ("trunk_tx", "trunk_ty")
