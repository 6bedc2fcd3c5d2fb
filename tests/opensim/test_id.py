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


def test_inverse_dynamics_equals_opensims(tmp_path):
    import tomlkit

    from symbio.dynamics import inverse_dynamics
    from symbio.motion import load_motion
    from symbio.motion.io import write_sto

    model = set_parameter(load_model(POINTS), "support.motion", "fixed")
    toml = tmp_path / "fixed.toml"
    toml.write_text(tomlkit.dumps(model_to_document(model)))
    traj = load_motion(model, "synthetic")
    mot = write_sto(tmp_path / "motion.mot", traj.t,
                    {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
                    in_degrees=True)
    osim = tmp_path / "fixed.osim"
    _run("symbio.opensim.export", str(toml), str(osim))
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
