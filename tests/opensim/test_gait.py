"""OpenSim's planar gait model and its walking trial (issue 16): ``symbio import-osim`` of
``subject01.osim`` (gait10dof18musc by Ajay Seth, after Delp et al. 1990; CC BY 3.0, see
tests/data/gait10dof18musc/README.md), checked against OpenSim 4.6 itself on every frame of
the recorded trial (OpenSim in a subprocess, as everywhere): muscle lengths and moment
arms, and inverse dynamics with the trial's ground reactions."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from symbio.geometry.posture import path_geometry
from symbio.model import load_model
from symbio.motion.formats.sto import read_sto_table
from tests.opensim.test_opensim import _opensim_available, _read_osim_table, _run

pytestmark = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)

DATA = Path(__file__).resolve().parents[1] / "data" / "gait10dof18musc"
OSIM = DATA / "subject01.osim"
IK = DATA / "subject01_walk_IK.mot"
GRF = DATA / "subject01_walk_grf.xml"
TRANSLATIONS = ("pelvis_tx", "pelvis_ty")


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("gait") / "subject01.toml"
    r = _run("symbio.opensim.importer", str(OSIM), str(out), "--loads", str(GRF))
    assert "welded bodies lumped" in r.stdout
    return out


def _trial() -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The IK coordinates [rad, m] by OpenSim name, and the times."""
    tab = read_sto_table(IK)
    return {k: (np.asarray(v, float) if k in TRANSLATIONS else np.radians(np.asarray(v)))
            for k, v in tab.columns.items()}, np.asarray(tab.t)


def test_the_import_keeps_the_model(imported):
    """Structure, names and lumped masses, from the .osim's own numbers."""
    model = load_model(imported)
    assert model.support.motion == "prescribed"
    assert model.support.coordinates == TRANSLATIONS
    assert {s.name for s in model.segments} == {
        "pelvis", "femur_r", "tibia_r", "talus_r", "femur_l", "tibia_l", "talus_l", "torso"}
    coords = {j.coordinates[0].name for j in model.joints}
    assert coords == {"pelvis_tilt", "hip_flexion_r", "knee_angle_r", "ankle_angle_r",
                      "hip_flexion_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension"}
    assert model.joint("knee_r").location is not None
    assert len(model.muscles) == 18
    masses = {b.get("name"): float(b.findtext("mass"))
              for b in ET.parse(OSIM).getroot().iter("Body")}
    foot = masses["talus_r"] + masses["calcn_r"] + masses["toes_r"]
    assert model.segment("talus_r").mass == pytest.approx(foot, rel=1e-14)
    total = sum(masses.values())
    assert sum(s.mass for s in model.segments) == pytest.approx(total, rel=1e-14)
    assert {(e.name, e.body, e.applied_to) for e in model.external_loads} == {
        ("right", "talus_r", "calcn_r"), ("left", "talus_l", "calcn_l")}
    # Millard muscles: ideal generators of F_max, with rigid-tendon Hill units beside them,
    # except where the rigid reading leaves the fibre no length in the joints' ranges
    assert model.muscle("vasti_r").physiology is not None
    assert model.muscle("vasti_r").force_max == pytest.approx(
        model.muscle("vasti_r").physiology.max_isometric_force)
    assert model.muscle("gastroc_r").physiology is None
    kinds = {p.active is not None for m in model.muscles for p in m.path.points}
    assert kinds == {True, False}
    assert any(p.moving is not None for m in model.muscles for p in m.path.points)


def test_lengths_and_moment_arms_equal_opensims_over_the_trial(imported, tmp_path):
    """All 18 muscles, every frame, every coordinate (OpenSim's getLength and
    computeMomentArm): measured 6e-16 m and 1.5e-14 m; the issue asks 1e-6 m."""
    model = load_model(imported)
    values, _ = _trial()
    frames = range(len(values["pelvis_tx"]))
    postures = [{k: float(v[i]) for k, v in values.items()} for i in frames]
    (tmp_path / "p.json").write_text(json.dumps(postures))
    _run("symbio.opensim.probe", str(OSIM), str(tmp_path / "p.json"), str(tmp_path / "o.json"))
    theirs = json.loads((tmp_path / "o.json").read_text())
    joint_of = {j.coordinates[0].name: j.name for j in model.joints}
    theta = {joint_of[c]: v for c, v in values.items() if c in joint_of}
    switched = 0
    for mu in model.muscles:
        g = path_geometry(model, theta, mu)
        L = np.array([o["length"][mu.name] for o in theirs])
        assert np.max(np.abs(g.length - L)) < 1e-9, mu.name
        for c, j in joint_of.items():
            r = np.array([o["moment_arm"][mu.name][c] for o in theirs])
            mine = np.broadcast_to(g.moment_arms.get(j, 0.0), r.shape)
            assert np.max(np.abs(mine - r)) < 1e-9, (mu.name, c)
        for c in TRANSLATIONS:  # a translation of the whole model changes no length
            assert max(abs(o["moment_arm"][mu.name][c]) for o in theirs) < 1e-12
        for p in mu.path.points:
            if p.active is not None:
                th = theta[p.active.joint]
                inside = (th >= p.active.lo) & (th <= p.active.hi)
                switched += int(inside.any() and not inside.all())
    assert switched >= 1  # the trial takes a conditional point in and out of its path


@pytest.mark.slow
def test_inverse_dynamics_equals_opensims_on_the_trial(imported, tmp_path):
    """symbio id with OpenSim's choices (no filter, quintic splines of the coordinates,
    natural cubic splines of the loads) against OpenSim 4.6's InverseDynamicsTool on the
    same kinematics and ground reactions: floating base (the pelvis' residual forces),
    branches, lumped feet, moving knees, loads on lumped bodies. Measured 5e-9 N or N m
    (OpenSim prints 8 decimals), at most 8e-11 of a coordinate's peak."""
    from symbio.dynamics import inverse_dynamics
    from symbio.motion import load_motion
    from symbio.motion.formats.external_loads import read_external_loads

    model = load_model(imported)
    _run("symbio.opensim.id_tool", str(OSIM), str(IK), str(tmp_path / "id.sto"), str(GRF))
    names, data = _read_osim_table(tmp_path / "id.sto")
    traj = load_motion(model, IK, spline="quintic", resample=1, output="samples")
    traj = traj.with_loads(*read_external_loads(GRF, model, traj.t))
    res = inverse_dynamics(model, traj)
    cols = res.columns()
    assert list(cols) == names[1:]  # OpenSim's columns, in its order
    np.testing.assert_allclose(res.time, data[:, 0], atol=1e-8)
    for c, v in cols.items():
        ref = data[:, names.index(c)]
        peak = np.max(np.abs(ref))
        assert np.max(np.abs(v - ref)) < 1e-9 * peak + 1e-8, c
    # the loads matter: without them the torques are far off
    bare = inverse_dynamics(model, load_motion(model, IK, spline="quintic", resample=1,
                                               output="samples").with_loads(
        np.zeros((len(traj.t), 10))))
    assert np.max(np.abs(bare.columns()["pelvis_ty_force"] - cols["pelvis_ty_force"])) > 100
    assert math.isfinite(float(np.sum(res.tau)))


def test_opensim_lowpass_equals_opensims_own(tmp_path):
    """symbio's ``filter="opensim"`` against OpenSim's Storage.pad(size/2) + lowpassIIR
    on the trial's IK file (times and every column)."""
    import subprocess
    import sys

    from symbio.motion.smoothing import opensim_lowpass

    out = tmp_path / "filtered.sto"
    code = (f"import opensim as osim\ns = osim.Storage({str(IK)!r})\n"
            "s.pad(s.getSize() // 2)\ns.lowpassIIR(6.0)\n"
            f"s.printResult(s, 'filtered', {str(tmp_path)!r}, -1, '.sto')\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=tmp_path, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    names, data = _read_osim_table(out)
    tab = read_sto_table(IK)
    cols = list(tab.columns)
    t, y = opensim_lowpass(np.asarray(tab.t), np.column_stack([tab.columns[c] for c in cols]),
                           6.0)
    assert t.shape == data[:, 0].shape
    np.testing.assert_allclose(t, data[:, 0], atol=1e-8)  # OpenSim prints 8 decimals
    for k, c in enumerate(cols):
        ref = data[:, names.index(c)]
        assert np.max(np.abs(y[:, k] - ref)) < 1e-7 * max(1.0, np.max(np.abs(ref))), c


@pytest.mark.slow
def test_inverse_dynamics_equals_the_published_result_with_opensims_filter(imported):
    """With OpenSim's choices — its 6 Hz low-pass (walk_Setup_ID.xml), quintic splines of
    the filtered coordinates, natural cubic splines of the loads, its output times —
    symbio id equals OpenSim's published subject01_walk_ID.sto to ≤ 2.2e-6 of each
    coordinate's peak on every frame (measured; the issue asks 1e-5)."""
    from symbio.dynamics import inverse_dynamics
    from symbio.motion import load_motion
    from symbio.motion.formats.external_loads import read_external_loads

    setup = ET.parse(DATA / "walk_Setup_ID.xml").getroot()
    cutoff = float(setup.findtext(".//lowpass_cutoff_frequency_for_coordinates"))
    assert cutoff == 6.0
    model = load_model(imported)
    names, data = _read_osim_table(DATA / "subject01_walk_ID.sto")
    traj = load_motion(model, IK, spline="quintic", resample=1, output=data[:, 0],
                       lowpass=cutoff, filter="opensim")
    traj = traj.with_loads(*read_external_loads(GRF, model, traj.t))
    cols = inverse_dynamics(model, traj).columns()
    assert sorted(cols) == sorted(names[1:])  # (OpenSim 3 wrote them in another order)
    for c, v in cols.items():
        ref = data[:, names.index(c)]
        assert np.max(np.abs(v - ref)) < 5e-6 * np.max(np.abs(ref)), c
    # without the filter the torques are far from the published ones (the comparison
    # can fail)
    raw = load_motion(model, IK, spline="quintic", resample=1, output=data[1:-1, 0])
    raw = raw.with_loads(*read_external_loads(GRF, model, raw.t))
    c = inverse_dynamics(model, raw).columns()["hip_flexion_r_moment"]
    ref = data[1:-1, names.index("hip_flexion_r_moment")]
    assert np.max(np.abs(c - ref)) > 1e-2 * np.max(np.abs(ref))


def _trial_motion(model):
    """The trial as OpenSim's SO takes it: 6 Hz OpenSim low-pass, quintic splines, the
    IK frames, the ground reactions."""
    from symbio.motion import load_motion
    from symbio.motion.formats.external_loads import read_external_loads

    traj = load_motion(model, IK, spline="quintic", resample=1, output="samples",
                       lowpass=6.0, filter="opensim")
    return traj.with_loads(*read_external_loads(GRF, model, traj.t))


@pytest.mark.slow
def test_static_optimization_of_the_trial(imported, tmp_path):
    """p = 2 with ideal muscles and OpenSim's reserves (optimal force 1 on every joint, the
    pelvis' residuals): symbio's objective J/J̄ + w Σ R² with w = 1 is OpenSim's
    Σ a² + Σ (R/1)² (J̄ = σ_max², all σ_max equal). (1) Every frame equals SciPy's
    bounded least squares (BVLS, an independent exact solver) on the same equations to
    1e-6 × F₀ (measured 5.6e-14); (2) OpenSim's
    StaticOptimization (tolerance 1e-4, the only one it converges at on every frame) on the
    same kinematics lies within its own convergence error: measured 12 N at most, median
    0.1 N (the issue: up to ~14 N from the exact optimum)."""
    from scipy.optimize import lsq_linear

    from symbio.solve import solve_motion

    model = load_model(imported)
    traj = _trial_motion(model)
    sol = solve_motion(model, traj, coords="joint_angles", reserve=1.0)
    assert np.all(sol.status == "optimal")
    F0 = np.array([m.force_max for m in model.muscles])
    from symbio.formulations import formulation
    from symbio.kernels import kernel_package
    from symbio.solve import build_problem

    kernels = kernel_package(model, ("joint_angles",)).load("auto")
    pb = build_problem(model, traj, "joint_angles", kernels)
    R = pb.B / pb.pcsa[None, None, :]  # moment arms (K, n, m)
    assert formulation("joint_angles", model).name == "joint_angles"
    for k in range(len(traj.t)):
        # the reserves eliminated, r = τ − G a: min ‖a‖² + ‖τ − G a‖², 0.01 ≤ a ≤ 1, a
        # bounded least-squares problem, solved exactly by SciPy's BVLS (an active set)
        G = R[k] * F0[None, :]
        m = G.shape[1]
        ref = lsq_linear(np.vstack([np.eye(m), G]), np.concatenate([np.zeros(m), pb.tau[k]]),
                         bounds=(0.01, 1.0), method="bvls", tol=1e-15)
        assert ref.success, (k, ref.message)
        np.testing.assert_allclose(sol.force[k], F0 * ref.x, rtol=0, atol=1e-6 * F0.max(),
                                   err_msg=f"frame {k}")
        np.testing.assert_allclose(sol.reserve[k], pb.tau[k] - G @ ref.x, rtol=0, atol=1e-6)
    # OpenSim's StaticOptimization, the same kinematics (its own 6 Hz filter), reserves
    _run("symbio.opensim.static_opt", str(OSIM), str(IK), str(tmp_path / "so"),
         "--loads", str(GRF), "--actuators", str(DATA / "gait10dof_Reserve_Actuators.xml"),
         "--tolerance", "1e-4", "--lowpass", "6")
    names, data = _read_osim_table(tmp_path / "so" / "so_StaticOptimization_force.sto")
    assert data.shape[0] == len(traj.t)
    np.testing.assert_allclose(data[:, 0], traj.t, atol=2e-6)  # its grid starts −5e-7 s
    diffs = np.column_stack([sol.force[:, i] - data[:, names.index(mu.name)]
                             for i, mu in enumerate(model.muscles)])
    assert np.max(np.abs(diffs)) < 20.0
    assert np.median(np.abs(diffs)) < 0.5


@pytest.mark.slow
def test_the_trial_report_is_made(imported, tmp_path):
    """examples/python/gait_trial.py writes its figure and report from the runs it makes."""
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[2] / "examples" / "python" / "gait_trial.py"
    done = subprocess.run([sys.executable, str(script), "-o", str(tmp_path), "--model",
                           str(imported)], capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr[-3000:]
    report = (tmp_path / "gait_trial.md").read_text(encoding="utf-8")
    assert "frames optimal: 151 of 151" in report
    assert "CC BY 3.0" in report and "Ajay Seth" in report
    assert (tmp_path / "gait_trial.png").stat().st_size > 10_000


@pytest.mark.slow
def test_three_coordinate_sets_agree_on_the_gait_model(imported):
    """Joint (absolute angles), relative (joint angles) and natural coordinates give the
    same forces and joint reactions on the real model (floating base, branches, lumped
    feet, moving knees, conditional and moving path points). The pelvis' tilt and the
    lumbar joint have no muscles, and a reserve is a different thing in each set, so two
    test actuators are added on each (straight lines: support to pelvis, pelvis to torso)
    and no reserves are used; frames where the test actuators cannot cope are infeasible
    in every set alike. Measured: 1.5e-13 × F₀, reactions 7e-10 N."""
    from symbio.model import model_to_document, set_parameter
    from symbio.solve import solve_motion

    model = load_model(imported)
    muscles = dict(model_to_document(model)["muscles"])

    def line(a, at_a, b, at_b):
        return {"pcsa": 2e-3, "path": {"type": "points", "origin": {"body": a, "at": at_a},
                                       "insertion": {"body": b, "at": at_b}}}

    muscles["tilt_a"] = line("ground", [0.3, 0.0], "pelvis", [-0.05, 0.3])
    muscles["tilt_b"] = line("ground", [-0.3, 0.0], "pelvis", [-0.05, -0.3])
    muscles["back_a"] = line("pelvis", [0.0, 0.15], "torso", [-0.3, 0.1])
    muscles["back_b"] = line("pelvis", [0.0, -0.15], "torso", [-0.3, -0.1])
    model = set_parameter(model, "muscles", muscles)
    traj = _trial_motion(model)
    sols = {c: solve_motion(model, traj, coords=c)
            for c in ("joint_angles", "absolute_angles", "natural")}
    ok = np.logical_and.reduce([s.status == "optimal" for s in sols.values()])
    assert ok.sum() > 0.8 * len(ok)
    for s in sols.values():  # the same frames are infeasible in every set
        assert np.array_equal(s.status == "optimal", ok)
    F0 = max(mu.force_max for mu in model.muscles)
    ref = sols["joint_angles"]
    for c, s in sols.items():
        assert np.max(np.abs(s.force[ok] - ref.force[ok])) < 1e-6 * F0, c
        for j in ref.reactions:
            assert np.max(np.abs(s.reactions[j][ok] - ref.reactions[j][ok])) < 1e-6, (c, j)


@pytest.mark.parametrize("text, says", [
    ('<?xml version="1.0"?><OpenSimDocument><ExternalLoads><objects><ExternalForce name="x">'
     "<applied_to_body>nobody</applied_to_body></ExternalForce></objects></ExternalLoads>"
     "</OpenSimDocument>", "not a body of the model"),
    ("<oops", "not well-formed XML"),
])
def test_a_bad_loads_file_is_a_clear_error(tmp_path, text, says):
    import subprocess
    import sys

    bad = tmp_path / "loads.xml"
    bad.write_text(text)
    done = subprocess.run([sys.executable, "-m", "symbio.cli", "import-osim", str(OSIM), "-o",
                           str(tmp_path / "o.toml"), "--loads", str(bad)],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 2, done.stderr[-2000:]
    assert says in done.stderr and "Traceback" not in done.stderr
    assert not (tmp_path / "o.toml").exists()
