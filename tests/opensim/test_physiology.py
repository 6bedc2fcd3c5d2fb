"""Physiological static optimization (issue 15) against OpenSim's StaticOptimization with
``use_muscle_physiology``, on the same exported model (straight-line paths, rigid-tendon
``DeGrooteFregly2016Muscle``) and motion; OpenSim in a subprocess, as everywhere.

What OpenSim 4.6 computes there (measured, tests below and symbio/opensim/static_opt.py):
F = a·F₀·f_L(l̃)·f_V(ṽ) — it leaves out the passive fibre force and the pennation's cos α
even when the muscle has them. symbio's Phys. 2 is that model when the unit has no passive
force and no pennation, which is what the agreement test compares; with either, OpenSim's
forces are its activations times symbio's F₀ f_L f_V, without what it leaves out (second
test). Thelen2003Muscle keeps the cos α (third test).
"""

from __future__ import annotations

import numpy as np
import pytest

from symbio.geometry.posture import path_length
from symbio.model import load_model, model_to_document, set_parameter
from tests.opensim.test_opensim import POINTS, _opensim_available, _read_osim_table, _run

pytestmark = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)


def _hill_model(traj_model, traj, **extra):
    """The points upper limb with a Hill unit on every muscle: tendon slack length half
    the shortest musculotendon length over the joints' ranges, the optimal fibre length the
    rest of its mean length over the motion."""
    model = traj_model
    for mu in model.muscles:
        ls = np.array([path_length(model, dict(zip(traj.joint_names, th, strict=True)), mu)
                       for th in traj.theta[::5]])
        # half the shortest length over the joints' whole ranges (the model's check)
        slack = 0.5 * min(path_length(model, {"S": s, "E": e}, mu)
                          for s in np.linspace(*model.joint("S").range, 13)
                          for e in np.linspace(*model.joint("E").range, 13))
        model = set_parameter(model, f"muscles.{mu.name}.physiology", {
            "optimal_fiber_length": float(ls.mean() - slack),
            "tendon_slack_length": float(slack), **extra})
    return model


def _solve_both(tmp_path, **extra):
    import tomlkit

    from symbio.motion import load_motion
    from symbio.motion.io import write_sto
    from symbio.solve import solve_motion

    base = set_parameter(load_model(POINTS), "support.motion", "fixed")
    traj = load_motion(base, "synthetic")
    model = _hill_model(base, traj, **extra)
    toml = tmp_path / "hill.toml"
    toml.write_text(tomlkit.dumps(model_to_document(model)))
    mot = write_sto(tmp_path / "motion.mot", traj.t,
                    {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
                    in_degrees=True)
    osim = tmp_path / "hill.osim"
    _run("symbio.opensim.export", str(toml), str(osim))
    kind = "Thelen2003Muscle" if extra.get("curves") == "Thelen2003" else "DeGrooteFregly2016Muscle"
    assert kind in osim.read_text()
    _run("symbio.opensim.static_opt", str(osim), str(mot), str(tmp_path / "so"),
         "--physiology")
    names, data = _read_osim_table(tmp_path / "so" / "so_StaticOptimization_force.sto")
    assert np.allclose(data[:, 0], traj.t, atol=1e-9)
    # symbio on the kinematics OpenSim uses: quintic splines of the same samples
    sol = solve_motion(model, mot, cost="stress", p=2, muscles="phys2", spline="quintic",
                       resample=1, output="samples")
    assert np.all(sol.status == "optimal")
    f_os = np.column_stack([data[:, names.index(m)] for m in sol.muscle_names])
    f0 = np.array([mu.physiology.max_isometric_force for mu in model.muscles])
    names, act = _read_osim_table(tmp_path / "so" / "so_StaticOptimization_activation.sto")
    a_os = np.column_stack([act[:, names.index(m)] for m in sol.muscle_names])
    _solve_both.last = (mot, a_os)  # for the tests that look at OpenSim's activations
    return model, sol, f_os, f0


def test_phys2_equals_opensim_static_optimization_with_physiology(tmp_path):
    """No passive force, no pennation: OpenSim's model and symbio's Phys. 2 are the same
    problem; the forces agree to 1e-3 of F₀ on every frame (OpenSim takes q̈ from a second
    spline through its velocities, symbio from its own spline: the ends differ most)."""
    model, sol, f_os, f0 = _solve_both(tmp_path, passive_force=False)
    err = np.abs(f_os - sol.force) / f0
    assert np.max(err) < 1e-3, (np.max(err), np.unravel_index(np.argmax(err), err.shape))
    # not vacuous: the muscles work, and l̃ and f_V vary over the motion
    assert np.max(sol.activation()) > 0.1
    assert np.max(sol.force / f0) > 0.1


def test_opensim_leaves_out_the_passive_force_and_the_pennation(tmp_path):
    """With the passive force on and 20° of pennation, OpenSim's static optimization
    reports F = a·F₀·f_L·f_V (its own activations a): symbio's gain F₀ f_L f_V cos α over
    cos α, without the offset F₀ f_PE cos α — while symbio's forces are g a + p with p ≠ 0.
    (What OpenSim 4.6 does, measured: symbio/opensim/static_opt.py.)"""
    from symbio.formulations import formulation
    from symbio.kernels import kernel_package
    from symbio.motion import load_motion
    from symbio.solve import activation_map

    model, sol, f_os, f0 = _solve_both(tmp_path, pennation_angle="20 deg")
    mot, a_os = _solve_both.last
    motion = load_motion(model, mot, resample=1, output="samples", spline="quintic")
    kernels = kernel_package(model, ("absolute_angles",)).load("auto")
    amap, _ = activation_map(model, "absolute_angles", kernels, motion)
    q = formulation("absolute_angles", model).coordinates(motion)[0]
    lengths = kernels.absolute_angles_muscle_lengths(q, motion.support_inputs())[:, :, 0]
    cos_alpha = np.column_stack([mu.physiology.fiber(lengths[:, j], 0.0)[2]
                                 for j, mu in enumerate(model.muscles)])
    assert np.min(cos_alpha) < 0.99
    err = np.abs(f_os - a_os * amap.gain / cos_alpha) / f0
    assert np.max(err) < 1e-5, np.max(err)
    # symbio's forces carry the passive part, OpenSim's do not
    np.testing.assert_allclose(sol.force, amap.forces(sol.activation()), rtol=0,
                               atol=1e-9 * f0.max())
    assert np.max(amap.offset / f0) > 1e-2
    assert np.max(np.abs(f_os - sol.force) / f0) > 1e-2


def test_import_reads_the_units_back(tmp_path):
    """export → import: every muscle's Hill unit comes back (DeGrooteFregly2016Muscle's
    parameters, its min control as a_min, its passive-force switch)."""
    import tomlkit

    from symbio.motion import load_motion

    base = set_parameter(load_model(POINTS), "support.motion", "fixed")
    model = _hill_model(base, load_motion(base, "synthetic"), pennation_angle="7 deg",
                        activation_time="12 ms", min_activation=0.02)
    model = set_parameter(model, "muscles.m2.physiology.passive_force", False)
    toml = tmp_path / "hill.toml"
    toml.write_text(tomlkit.dumps(model_to_document(model)))
    osim = tmp_path / "hill.osim"
    _run("symbio.opensim.export", str(toml), str(osim))
    back = tmp_path / "back.toml"
    _run("symbio.opensim.importer", str(osim), str(back))
    again = load_model(back)
    for mu in model.muscles:
        ours, theirs = mu.physiology, again.muscle(mu.name).physiology
        assert theirs is not None, mu.name
        for field in ("max_isometric_force", "optimal_fiber_length", "tendon_slack_length",
                      "pennation_angle", "max_contraction_velocity", "activation_time",
                      "deactivation_time", "min_activation", "passive_force"):
            assert getattr(theirs, field) == pytest.approx(getattr(ours, field), rel=1e-12), (
                mu.name, field)


def test_thelen_units_equal_opensim_thelen_muscles(tmp_path):
    """Thelen (2003) curves, exported as Thelen2003Muscle: OpenSim's static optimization
    takes F = a·F₀·f_L·f_V·cos α (pennation included, passive force not), which is symbio's
    Phys. 2 with the passive force off — with pennation this time."""
    model, sol, f_os, f0 = _solve_both(tmp_path, passive_force=False, curves="Thelen2003",
                                       min_activation=0.01, pennation_angle="8 deg")
    assert all(type(mu.physiology.curves).__name__ == "Thelen2003" for mu in model.muscles)
    err = np.abs(f_os - sol.force) / f0
    assert np.max(err) < 1e-3, (np.max(err), np.unravel_index(np.argmax(err), err.shape))
    assert np.max(sol.force / f0) > 0.1
