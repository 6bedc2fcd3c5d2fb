"""OpenSim export (issue 7): the exported model loads in OpenSim, its muscle lengths and
moment arms equal symbio's, and OpenSim's StaticOptimization gives symbio's forces.

OpenSim bundles its own CasADi, which clashes with ours, so every OpenSim call runs in a
subprocess (``python -m symbio.opensim.*``) and results come back through files. Skipped
when ``opensim`` cannot be imported in a fresh process (install the ``opensim`` extra).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.geometry.posture import moment_arm, path_length
from symbio.model import load_model, set_parameter

ROOT = Path(__file__).resolve().parents[2]
POINTS = ROOT / "symbio" / "models" / "upper_limb_points.toml"
UPPER_OI = ROOT / "symbio" / "models" / "upper_limb_oi.toml"


def _opensim_available() -> bool:
    try:
        r = subprocess.run(
            [sys.executable, "-c", "import opensim"], capture_output=True, timeout=120
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


pytestmark = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)


def _run(*args: str) -> subprocess.CompletedProcess:
    r = subprocess.run(
        [sys.executable, "-m", *args], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert not (ROOT / "opensim.log").exists(), "OpenSim wrote opensim.log into the repository"
    assert r.returncode == 0, r.stderr[-3000:]
    return r


def _postures(model, n: int = 7) -> list[dict[str, float]]:
    rng = np.random.default_rng(7)
    out = []
    for _ in range(n):
        out.append(
            {
                j.name: float(
                    rng.uniform(max(j.range[0], -math.pi + 0.1), min(j.range[1], math.pi - 0.1))
                )
                for j in model.joints
            }
        )
    return out


def _probe(osim: Path, postures, tmp_path: Path) -> list[dict]:
    pf, of = tmp_path / "postures.json", tmp_path / "probe.json"
    pf.write_text(json.dumps(postures))
    _run("symbio.opensim.probe", str(osim), str(pf), str(of))
    return json.loads(of.read_text())


def test_cli_exports_upper_limb_oi_skipping_effective_paths(tmp_path):
    out = tmp_path / "oi.osim"
    r = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "export-osim", str(UPPER_OI), "-o", str(out)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    assert "m1, m2, m3, m4, m7, m8" in r.stderr and "prescribed" in r.stderr
    text = out.read_text()
    for name in ("m5", "m6", '<PinJoint name="S">', '<PinJoint name="E">'):
        assert name in text
    assert '<PathActuator name="m1">' not in text


@pytest.mark.parametrize("kind", ["path_actuator", "rigid_tendon"])
def test_lengths_and_moment_arms_equal_symbio(tmp_path, kind):
    model = load_model(POINTS)
    osim = tmp_path / "points.osim"
    _run("symbio.opensim.export", str(POINTS), str(osim), "--muscle-kind", kind)
    postures = _postures(model)
    res = _probe(osim, postures, tmp_path)
    worst_l = worst_r = 0.0
    for theta, o in zip(postures, res, strict=True):
        for mu in model.muscles:
            worst_l = max(worst_l, abs(o["length"][mu.name] - path_length(model, theta, mu.path)))
            crossed = model.crossed_joints(mu)
            for j in model.joints:
                ours = moment_arm(model, theta, mu, j.name) if j.name in crossed else 0.0
                worst_r = max(worst_r, abs(o["moment_arm"][mu.name][j.name] - ours))
    assert worst_l < 1e-9 and worst_r < 1e-9, (worst_l, worst_r)


def test_opensim_moment_arm_sign_is_minus_dl_dtheta(tmp_path):
    """OpenSim's computeMomentArm is −∂l/∂q, as symbio's (checked by finite differences of
    OpenSim's own lengths)."""
    osim = tmp_path / "points.osim"
    _run("symbio.opensim.export", str(POINTS), str(osim))
    h = 1e-6
    base = {"S": 0.4, "E": 1.0}
    postures = [base] + [{**base, j: base[j] + s * h} for j in base for s in (1, -1)]
    res = _probe(osim, postures, tmp_path)
    for k, j in enumerate(base):
        plus, minus = res[1 + 2 * k], res[2 + 2 * k]
        for mu, arms in res[0]["moment_arm"].items():
            fd = -(plus["length"][mu] - minus["length"][mu]) / (2 * h)
            assert abs(fd - arms[j]) < 1e-7, (mu, j, fd, arms[j])


def _read_osim_table(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    k = next(i for i, s in enumerate(lines) if s.strip() == "endheader")
    names = lines[k + 1].split()
    data = np.array([[float(v) for v in s.split()] for s in lines[k + 2 :] if s.strip()])
    return names, data


def test_static_optimization_matches_symbio_solve(tmp_path):
    """min Σ a² with F = a·A·σ_max (OpenSim, activation exponent 2) is symbio's stress
    cost p = 2 when every muscle has the same σ_max (as in the upper limb). The support is
    fixed on both sides (the exported model has no support motion)."""
    import tomlkit

    from symbio.model import model_to_document
    from symbio.motion import load_motion
    from symbio.motion.io import write_sto
    from symbio.solve import solve_motion

    model = set_parameter(load_model(POINTS), "support.motion", "fixed")
    assert len({mu.stress_max for mu in model.muscles}) == 1
    toml = tmp_path / "fixed.toml"
    toml.write_text(tomlkit.dumps(model_to_document(model)))
    traj = load_motion(model, "synthetic")
    mot = write_sto(
        tmp_path / "motion.mot",
        traj.t,
        {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
        in_degrees=True,
    )
    sol = solve_motion(model, traj, cost="stress", p=2)
    assert np.all(sol.status == "optimal")

    osim = tmp_path / "fixed.osim"
    _run("symbio.opensim.export", str(toml), str(osim))
    _run("symbio.opensim.static_opt", str(osim), str(mot), str(tmp_path / "so"))
    names, data = _read_osim_table(tmp_path / "so" / "so_StaticOptimization_force.sto")
    assert np.allclose(data[:, 0], traj.t, atol=1e-9)
    f_os = np.column_stack([data[:, names.index(m)] for m in sol.muscle_names])
    scale = np.max(np.abs(sol.force), axis=1, keepdims=True)
    rel = np.abs(f_os - sol.force) / scale
    # measured: max 5.7e-4 (first/last frame, spline end conditions), median 1.5e-5;
    # OpenSim differentiates its own splines of the coordinates (../shared/DESIGN.md)
    assert np.max(rel) < 1e-3, (np.max(rel), int(np.argmax(np.max(rel, axis=1))))
