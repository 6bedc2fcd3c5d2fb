"""External loads given with a motion (symbio.motion.formats.external_loads, issue 16):
OpenSim's ExternalLoads XML and its data file, read into a model's external loads."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import load_model, loads_model, set_parameter
from symbio.motion import MotionError, load_motion
from symbio.motion.formats.external_loads import read_external_loads
from symbio.motion.io import write_sto

DATA = Path(__file__).resolve().parents[1] / "data" / "gait10dof18musc"

FEET = """
[model]
name = "feet"
[support]
name = "ground"
[segments.calcn_r]
mass = "1 kg"
length = "0.2 m"
com = ["0.1 m", "0 m"]
inertia = "0.01 kg m^2"
[segments.calcn_l]
mass = "1 kg"
length = "0.2 m"
com = ["0.1 m", "0 m"]
inertia = "0.01 kg m^2"
[joints.ankle_r]
parent = "ground"
child = "calcn_r"
[joints.ankle_l]
parent = "ground"
child = "calcn_l"
[external_loads.right]
body = "calcn_r"
[external_loads.left]
body = "calcn_l"
"""

XML = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="loads">
    <objects>
      <ExternalForce name="{name}">
        <applied_to_body>{body}</applied_to_body>
        <force_expressed_in_body>{frame}</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>f_v</force_identifier>
        <point_identifier>f_p</point_identifier>
        <torque_identifier>f_t</torque_identifier>
      </ExternalForce>
    </objects>
    <datafile>loads.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
"""


@pytest.mark.skipif(not DATA.is_dir(), reason="the shared reference data are not here")
def test_the_walking_trials_ground_reactions():
    """subject01's ground reactions (CC BY 3.0, OpenSim's gait10dof18musc pipeline, by Ajay
    Seth et al.): both feet found by name, the free moments about the plane's normal kept
    (up to 6.9 N m, as the issue measured), the out-of-plane parts noted."""
    model = loads_model(FEET, "feet.toml")
    t = np.linspace(0.5, 2.0, 301)
    values, notes = read_external_loads(DATA / "subject01_walk_grf.xml", model, t)
    assert values.shape == (301, 10)
    whole = np.linspace(0.0, 2.5, 1501)
    values, _ = read_external_loads(DATA / "subject01_walk_grf.xml", model, whole)
    assert 6.8 < np.max(np.abs(values[:, 9])) < 7.0  # the left foot's M_z
    assert np.max(values[:, 1]) > 700 and np.max(values[:, 6]) > 700  # body weight, each foot
    assert "right on calcn_r" in notes and "left out" in notes


def _files(tmp_path, t, name="push", body="S2", frame="ground", torque=True):
    cols = {"f_vx": 5 + 0 * t, "f_vy": -20 + t, "f_vz": 0 * t, "f_px": 0.1 + 0 * t,
            "f_py": -0.5 + 0 * t, "f_pz": 0 * t}
    if torque:
        cols.update({"f_tx": 0 * t, "f_ty": 0 * t, "f_tz": 2 * t})
    write_sto(tmp_path / "loads.mot", t, cols, name="loads", linear=tuple(cols))
    xml = tmp_path / "loads.xml"
    xml.write_text(XML.format(name=name, body=body, frame=frame))
    return xml


@pytest.fixture()
def pushed():
    return set_parameter(load_model("upper_limb"), "external_loads", {"push": {"body": "S2"}})


def test_values_at_the_motions_frames(tmp_path, pushed):
    t = np.linspace(0.0, 2.0, 21)
    xml = _files(tmp_path, t)
    at = np.array([0.0, 0.05, 1.0])
    values, _ = read_external_loads(xml, pushed, at)
    np.testing.assert_allclose(values[:, 1], -20 + at)  # linear between the samples
    np.testing.assert_allclose(values[:, 4], 2 * at)
    # by body when the names differ
    values, _ = read_external_loads(_files(tmp_path, t, name="other"), pushed, at)
    assert values.shape == (3, 5)


@pytest.mark.parametrize("change, words", [
    ({"body": "S1"}, "applied to 'S1'"),
    ({"name": "x", "body": "S1"}, "no external load named 'x'"),
    ({"frame": "S2"}, "only loads expressed in ground"),
])
def test_bad_files_name_what_is_wrong(tmp_path, pushed, change, words):
    xml = _files(tmp_path, np.linspace(0, 2, 5), **change)
    with pytest.raises(MotionError, match=words) as exc:
        read_external_loads(xml, pushed, np.array([0.5]))
    assert "loads.xml" in str(exc.value)


def test_refusals(tmp_path, pushed):
    xml = _files(tmp_path, np.linspace(0, 2, 5))
    with pytest.raises(MotionError, match="cover 0..2 s"):
        read_external_loads(xml, pushed, np.array([1.0, 3.0]))
    with pytest.raises(MotionError, match="declares no"):
        read_external_loads(xml, load_model("upper_limb"), np.array([1.0]))
    evil = tmp_path / "evil.xml"
    evil.write_text('<?xml version="1.0"?><!DOCTYPE a [<!ENTITY b "c">]><a>&b;</a>')
    with pytest.raises(MotionError, match="DOCTYPE"):
        read_external_loads(evil, pushed, np.array([1.0]))
    no_torque = _files(tmp_path, np.linspace(0, 2, 5), torque=False)
    with pytest.raises(MotionError, match="no column 'f_tz'"):
        read_external_loads(no_torque, pushed, np.array([1.0]))


def test_a_model_with_loads_needs_their_values(pushed):
    from symbio.solve import solve_motion

    with pytest.raises(MotionError, match="external loads \\(push\\)"):
        solve_motion(pushed, "synthetic")


def test_cli_loads(tmp_path, pushed, capsys):
    import tomlkit

    from symbio.model import model_to_document

    model_file = tmp_path / "pushed.toml"
    model_file.write_text(tomlkit.dumps(model_to_document(pushed)))
    traj = load_motion(pushed, "synthetic")
    mot = write_sto(tmp_path / "m.mot", traj.t,
                    {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)})
    xml = _files(tmp_path, np.linspace(0, 2, 41))
    assert main(["id", str(model_file), "--motion", str(mot), "--loads", str(xml), "-q"]) == 0
    assert main(["solve", str(model_file), "--motion", str(mot), "--loads", str(xml),
                 "-q"]) == 0
    assert main(["id", str(model_file), "--motion", str(mot), "-q"]) == 2
    assert "--loads" in capsys.readouterr().err
    assert main(["id", "upper_limb", "--loads", str(xml), "-q"]) == 2


def test_a_switched_off_force_is_left_out(tmp_path, pushed):
    """OpenSim 4 writes ``<appliesForce>false</appliesForce>`` (3: ``isDisabled``): the
    load is then zero, and the notes say so."""
    t = np.linspace(0, 2, 5)
    for tag in ("<appliesForce>false</appliesForce>", "<isDisabled>true</isDisabled>"):
        xml = _files(tmp_path, t)
        xml.write_text(xml.read_text().replace("<applied_to_body>",
                                               tag + "<applied_to_body>"))
        values, notes = read_external_loads(xml, pushed, np.array([0.5, 1.0]))
        assert np.all(values == 0) and "switched off" in notes


def test_declarations_are_refused_in_any_encoding(tmp_path, pushed):
    evil = tmp_path / "evil16.xml"
    evil.write_bytes('<?xml version="1.0" encoding="UTF-16"?><!DOCTYPE a [<!ENTITY b "c">]>'
                     '<a>&b;</a>'.encode("utf-16"))
    with pytest.raises(MotionError, match="DOCTYPE"):
        read_external_loads(evil, pushed, np.array([1.0]))


def test_a_force_needs_its_point(tmp_path, pushed):
    xml = _files(tmp_path, np.linspace(0, 2, 5))
    xml.write_text(xml.read_text().replace("<point_identifier>f_p</point_identifier>", ""))
    with pytest.raises(MotionError, match="ExternalForce 'push' has no <point_identifier>"):
        read_external_loads(xml, pushed, np.array([1.0]))


def test_cli_study_takes_the_loads(tmp_path, pushed, capsys):
    import tomlkit

    from symbio.model import model_to_document

    model_file = tmp_path / "pushed.toml"
    model_file.write_text(tomlkit.dumps(model_to_document(pushed)))
    xml = _files(tmp_path, np.linspace(0, 2, 41))
    assert main(["study", "coordinates", str(model_file), "-q", "-o",
                 str(tmp_path / "r")]) == 2
    assert "--loads" in capsys.readouterr().err
    assert main(["study", "coordinates", str(model_file), "--loads", str(xml), "-q", "-o",
                 str(tmp_path / "r")]) == 0
