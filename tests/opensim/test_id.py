"""``symbio id`` against OpenSim's InverseDynamicsTool on the same exported model and
motion (OpenSim in a subprocess, as everywhere): with the same kinematics — symbio's
quintic splines are OpenSim's GCVSplines — the joint torques agree to OpenSim's printed
precision; with symbio's default cubic splines the ends differ (spline end conditions)."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.model import load_model, model_to_document, set_parameter
from tests.opensim.test_opensim import POINTS, _opensim_available, _read_osim_table, _run

pytestmark = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)


def _exported(tmp_path, model):
    """``model`` exported to OpenSim and its synthetic task written as a .mot (degrees):
    (the .osim, the .mot, the trajectory)."""
    import tomlkit

    from symbio.motion import load_motion
    from symbio.motion.io import write_sto

    toml = tmp_path / "model.toml"
    toml.write_text(tomlkit.dumps(model_to_document(model)))
    traj = load_motion(model, "synthetic")
    mot = write_sto(tmp_path / "motion.mot", traj.t,
                    {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
                    in_degrees=True)
    osim = tmp_path / "model.osim"
    _run("symbio.opensim.export", str(toml), str(osim))
    return osim, mot, traj


def test_inverse_dynamics_equals_opensims(tmp_path):
    from symbio.dynamics import inverse_dynamics

    model = set_parameter(load_model(POINTS), "support.motion", "fixed")
    osim, mot, _ = _exported(tmp_path, model)
    _run("symbio.opensim.id_tool", str(osim), str(mot), str(tmp_path / "id.sto"))
    names, data = _read_osim_table(tmp_path / "id.sto")
    res = inverse_dynamics(model, mot, spline="quintic", resample=1, output="samples")
    assert np.allclose(data[:, 0], res.time, atol=1e-7)
    theirs = np.column_stack([data[:, names.index(c)] for c in res.columns()])
    peak = np.max(np.abs(theirs), axis=0)
    # measured 3.7e-10 of the peak: OpenSim prints 8 decimals
    assert np.max(np.abs(theirs - res.tau) / peak) < 1e-8
    cubic = inverse_dynamics(model, mot, resample=1, output="samples")
    assert np.max(np.abs(theirs - cubic.tau) / peak) > 1e-5  # the comparison can fail


def test_external_loads_equal_opensims(tmp_path):
    """A time-varying force with a moving point of application and a free moment on the
    forearm, given as OpenSim's ExternalLoads (XML and data): symbio id --loads and OpenSim's
    InverseDynamicsTool with the same file agree to its printed precision."""
    from symbio.dynamics import inverse_dynamics
    from symbio.motion import load_motion
    from symbio.motion.io import write_sto

    model = set_parameter(load_model(POINTS), "support.motion", "fixed")
    model = set_parameter(model, "external_loads", {"push": {"body": "S2"}})
    osim, mot, traj = _exported(tmp_path, model)
    # the loads' own samples: every motion frame and one between (at the frames both
    # tools use the data as given, whatever they interpolate with between samples)
    t = np.linspace(traj.t[0], traj.t[-1], 2 * len(traj.t) - 1)
    loads = {
        "push_force_vx": 10 * np.sin(3 * t), "push_force_vy": -25 + 5 * t,
        "push_force_vz": 3 + 0 * t,
        "push_force_px": 0.2 + 0.05 * t, "push_force_py": -0.4 + 0.1 * np.cos(t),
        "push_force_pz": 0 * t,
        "push_torque_x": 0 * t, "push_torque_y": 2 + 0 * t, "push_torque_z": 1.5 * np.cos(2 * t),
    }
    write_sto(tmp_path / "push.mot", t, loads, name="push", linear=tuple(loads))
    xml = tmp_path / "push.xml"
    xml.write_text("""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <ExternalLoads name="push">
    <objects>
      <ExternalForce name="push">
        <applied_to_body>S2</applied_to_body>
        <force_expressed_in_body>ground</force_expressed_in_body>
        <point_expressed_in_body>ground</point_expressed_in_body>
        <force_identifier>push_force_v</force_identifier>
        <point_identifier>push_force_p</point_identifier>
        <torque_identifier>push_torque_</torque_identifier>
      </ExternalForce>
    </objects>
    <groups />
    <datafile>push.mot</datafile>
  </ExternalLoads>
</OpenSimDocument>
""")
    _run("symbio.opensim.id_tool", str(osim), str(mot), str(tmp_path / "id.sto"), str(xml))
    names, data = _read_osim_table(tmp_path / "id.sto")
    from symbio.motion.formats.external_loads import read_external_loads

    motion = load_motion(model, mot, spline="quintic", resample=1, output="samples")
    values, notes = read_external_loads(xml, model, motion.t)
    assert "out-of-plane parts up to 3 N or N m left out" in notes
    res = inverse_dynamics(model, motion.with_loads(values, notes))
    theirs = np.column_stack([data[:, names.index(c)] for c in res.columns()])
    peak = np.max(np.abs(theirs), axis=0)
    err = np.max(np.abs(theirs - res.tau) / peak)
    assert err < 1e-8, err  # measured 2.6e-10 of the peak (OpenSim prints 8 decimals)
    unloaded = inverse_dynamics(set_parameter(model, "external_loads", {}), mot,
                                spline="quintic", resample=1, output="samples")
    assert np.max(np.abs(theirs - unloaded.tau) / peak) > 1e-2
