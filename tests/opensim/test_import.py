"""OpenSim import (issue 7) and OpenSim reading back symbio's .sto/.mot files.

Every OpenSim call runs in a subprocess (its bundled CasADi clashes with ours); skipped when
``opensim`` cannot be imported in a fresh process.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from symbio.geometry.posture import moment_arm
from symbio.model import EffectivePath, PointsPath, load_model
from tests.opensim.test_opensim import POINTS, ROOT, _opensim_available

pytestmark = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)


def _py(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    r = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=600
    )
    assert not (ROOT / "opensim.log").exists(), "OpenSim wrote opensim.log into the repository"
    if check:
        assert r.returncode == 0, r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def exported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("osim") / "points.osim"
    _py("-m", "symbio.opensim.export", str(POINTS), str(out))
    return out


def _import(osim: Path, out: Path, *extra: str, check: bool = True):
    return _py("-m", "symbio.cli", "import-osim", str(osim), "-o", str(out), *extra, check=check)


def test_round_trip_equals_original(exported, tmp_path):
    out = tmp_path / "back.toml"
    _import(exported, out, "--support-name", "S0")
    text = out.read_text()
    assert text.startswith("# Imported from the OpenSim model points.osim")
    orig, back = load_model(POINTS), load_model(out)
    assert back.support.name == orig.support.name and back.support.motion == "fixed"
    assert back.stress_max == orig.stress_max
    for a, b in zip(orig.segments, back.segments, strict=True):
        assert a.name == b.name
        np.testing.assert_allclose(
            [a.mass, a.length, *a.com, a.inertia], [b.mass, b.length, *b.com, b.inertia],
            rtol=0, atol=1e-12,
        )
    for a, b in zip(orig.joints, back.joints, strict=True):
        assert (a.name, a.parent, a.child) == (b.name, b.parent, b.child)
        np.testing.assert_allclose([*a.at, *a.range], [*b.at, *b.range], rtol=0, atol=1e-12)
    assert [m.name for m in orig.muscles] == [m.name for m in back.muscles]
    for a, b in zip(orig.muscles, back.muscles, strict=True):
        assert abs(a.pcsa - b.pcsa) <= 1e-12 * a.pcsa
        assert abs(a.stress_min - b.stress_min) <= 1e-9
        assert isinstance(b.path, PointsPath)
        assert [p.body for p in a.path.points] == [p.body for p in b.path.points]
        np.testing.assert_allclose(
            [p.at for p in a.path.points], [p.at for p in b.path.points], rtol=0, atol=1e-12
        )
    assert [(m.name, m.body) for m in orig.markers] == [(m.name, m.body) for m in back.markers]
    np.testing.assert_allclose(
        [m.at for m in orig.markers], [m.at for m in back.markers], rtol=0, atol=1e-12
    )
    for k, v in orig.reference_posture.items():
        assert abs(back.reference_posture[k] - v) < 1e-12


def test_sigma_max_flag_scales_pcsa(exported, tmp_path):
    out = tmp_path / "s.toml"
    _import(exported, out, "--support-name", "S0", "--sigma-max", "0.375")
    orig, back = load_model(POINTS), load_model(out)
    for a, b in zip(orig.muscles, back.muscles, strict=True):
        assert abs(b.pcsa - 2 * a.pcsa) <= 1e-12 * a.pcsa


def test_fitted_moment_arms_match_points_paths(exported, tmp_path):
    out = tmp_path / "fit.toml"
    r = _import(exported, out, "--support-name", "S0", "--fit-moment-arms")
    errs = {
        (m, j): float(e)
        for m, j, e in re.findall(r"^fit (\w+) (\w+): max ([0-9.eE+-]+) mm", r.stdout, re.M)
    }
    orig, back = load_model(POINTS), load_model(out)
    fitted = [m for m in back.muscles if isinstance(m.path, EffectivePath)]
    assert {m.name for m in fitted} >= {"m1", "m3"}, r.stdout
    kept = {m.name for m in back.muscles} - {m.name for m in fitted}
    for name in kept:
        assert f"{name}: " in r.stdout and "kept its points path" in r.stdout
    text = out.read_text()
    for mu in fitted:
        for c in mu.path.crossings:
            emax = errs[(mu.name, c.joint)]
            assert f"max {emax:.4g} mm" in text  # reported as a TOML comment too
            lo, hi = orig.joint(c.joint).range
            worst = 0.0
            for th in np.linspace(lo, hi, 61):
                posture = dict(orig.reference_posture, **{c.joint: float(th)})
                r_sym = moment_arm(orig, posture, orig.muscle(mu.name), c.joint)
                r_fit = c.signed_moment_arm(float(th))
                worst = max(worst, abs(r_fit - r_sym) * 1e3)
            assert worst <= emax * (1 + 1e-3) + 1e-6, (mu.name, c.joint, worst, emax)
            assert c.moment_arm.variable == "included_angle"


@pytest.mark.parametrize(
    "edit, component",
    [
        ("rotated", "PinJoint 'E'"),
        ("ball", "BallJoint 'E'"),
    ],
)
def test_non_planar_model_is_rejected(exported, tmp_path, edit, component):
    xml = exported.read_text()
    if edit == "rotated":
        # the elbow's parent frame rotated about x: its pin axis leaves the plane
        i = xml.index('<PinJoint name="E">')
        j = xml.index("<orientation>0 0 0</orientation>", i)
        xml = xml[:j] + "<orientation>1.5707963 0 0</orientation>" + xml[j + 33 :]
    bad = tmp_path / "bad.osim"
    if edit == "ball":
        _py("-c", BALL_MODEL, str(bad))
    else:
        bad.write_text(xml)
    out = tmp_path / "bad.toml"
    r = _import(bad, out, check=False)
    assert r.returncode == 2, (r.returncode, r.stdout[-2000:], r.stderr[-2000:])
    assert component in r.stderr, r.stderr[-2000:]
    assert not out.exists()


BALL_MODEL = textwrap.dedent(
    """
    import sys
    import opensim as osim
    osim.Logger.removeFileSink()
    om = osim.Model()
    b = osim.Body("S1", 1.0, osim.Vec3(0, -0.1, 0), osim.Inertia(0.01, 0.01, 0.01))
    om.addBody(b)
    z = osim.Vec3(0, 0, 0)
    om.addJoint(osim.BallJoint("E", om.getGround(), z, z, b, z, z))
    om.finalizeConnections()
    om.initSystem()
    om.printToXML(sys.argv[1])
    """
)

READ_TABLE = textwrap.dedent(
    """
    import json, sys
    import opensim as osim
    osim.Logger.removeFileSink()
    t = osim.TimeSeriesTable(sys.argv[1])
    labels = list(t.getColumnLabels())
    rows = [[t.getIndependentColumn()[i]] + [t.getRowAtIndex(i)[k] for k in range(len(labels))]
            for i in range(t.getNumRows())]
    json.dump({"labels": labels, "rows": rows,
               "inDegrees": t.getTableMetaDataAsString("inDegrees")}, open(sys.argv[2], "w"))
    """
)

READ_COORDS = textwrap.dedent(
    """
    import json, sys
    import opensim as osim
    osim.Logger.removeFileSink()
    om = osim.Model(sys.argv[1]); om.initSystem()
    sto = osim.Storage(sys.argv[2])
    deg = sto.isInDegrees()
    if deg:
        om.getSimbodyEngine().convertDegreesToRadians(sto)
    cs = om.getCoordinateSet()
    out = {"inDegrees": deg, "coords": {}}
    a = sto.getColumnLabels()
    labels = [a.get(k) for k in range(a.getSize())]
    for i in range(cs.getSize()):
        name = cs.get(i).getName()
        col = osim.ArrayDouble()
        sto.getDataColumn(name, col)
        out["coords"][name] = [col.get(k) for k in range(col.getSize())]
    out["labels"] = labels
    json.dump(out, open(sys.argv[3], "w"))
    """
)


def test_opensim_reads_solve_results_sto(tmp_path):
    sto = tmp_path / "results.sto"
    r = _py("-m", "symbio.cli", "solve", str(POINTS), "-o", str(sto), "-q")
    assert sto.exists(), r.stdout
    from symbio.motion.io import read_sto_table

    # OpenSim's StaticOptimization layout: the actuators' forces, and their activations
    for path in (sto, tmp_path / "results_activation.sto"):
        ours = read_sto_table(path)
        out = tmp_path / "read.json"
        _py("-c", READ_TABLE, str(path), str(out))
        got = json.loads(out.read_text())
        assert got["labels"] == list(ours.columns) == [f"m{i}" for i in range(1, 9)]
        data = np.array(got["rows"])
        expected = np.column_stack([ours.t, *ours.columns.values()])
        assert data.shape == expected.shape == (360, 1 + 8)
        np.testing.assert_allclose(data, expected, rtol=1e-15, atol=0)
        assert got["inDegrees"] == "no"


def test_opensim_reads_synthetic_mot_in_degrees(exported, tmp_path):
    from symbio.motion import load_motion
    from symbio.motion.io import write_sto

    model = load_model(POINTS)
    traj = load_motion(model, "synthetic")
    mot = write_sto(
        tmp_path / "motion.mot",
        traj.t,
        {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
        in_degrees=True,
    )
    assert "\tS\tE" in mot.read_text() or "\tE\tS" in mot.read_text()
    out = tmp_path / "coords.json"
    _py("-c", READ_COORDS, str(exported), str(mot), str(out))
    got = json.loads(out.read_text())
    assert got["inDegrees"] is True
    assert set(got["coords"]) == set(traj.joint_names)
    for k, j in enumerate(traj.joint_names):
        assert j in got["labels"]  # not ignored
        q = np.array(got["coords"][j])
        assert q.shape == traj.t.shape
        # written in degrees, converted back by OpenSim: no 57.3 scaling
        np.testing.assert_allclose(q, traj.theta[:, k], rtol=1e-12, atol=1e-12)
        assert np.max(np.abs(q)) < 2 * math.pi


def test_an_imported_model_keeps_opensim_coordinate_names(exported, tmp_path):
    """An OpenSim coordinate named unlike its joint (elbow_flexion of joint E) becomes the
    joint's ``coordinates``: a .mot with OpenSim's column names is then read as it is."""
    from symbio.motion import load_motion, save_trajectory

    osim = tmp_path / "renamed.osim"
    text = exported.read_text(encoding="utf-8")
    assert text.count('<Coordinate name="E">') == 1
    osim.write_text(text.replace('<Coordinate name="E">', '<Coordinate name="elbow_flexion">'),
                    encoding="utf-8")
    out = tmp_path / "renamed.toml"
    _import(osim, out, "--support-name", "S0")
    model = load_model(out)
    joint = next(j for j in model.joints if j.child == "S2")
    assert [c.name for c in joint.coordinates] == ["elbow_flexion"]
    assert (joint.coordinates[0].sign, joint.coordinates[0].offset) == (1.0, 0.0)
    # a motion file in OpenSim's names reads as the one in symbio's names
    traj = load_motion(model, "synthetic", frames=40, resample=1, output="samples")
    ours = tmp_path / "ours.mot"
    save_trajectory(ours, traj)
    lines = ours.read_text().splitlines()
    k = lines.index("endheader") + 1
    cols = lines[k].split("\t")
    assert joint.name in cols
    lines[k] = "\t".join("elbow_flexion" if c == joint.name else c for c in cols)
    theirs = tmp_path / "theirs.mot"
    theirs.write_text("\n".join(lines) + "\n")
    a = load_motion(model, ours, resample=1, output="samples")
    b = load_motion(model, theirs, resample=1, output="samples")
    np.testing.assert_array_equal(a.theta, b.theta)


def test_quintic_splines_are_opensims_gcvsplines(tmp_path):
    """``--spline quintic`` (symbio.motion.smoothing.quintic_spline) is the spline OpenSim's
    tools fit to coordinates — ``GCVSplineSet(5, storage)``, GCVSpline of degree 5 with
    zero error variance — in value, first and second derivative, on uneven samples."""
    from symbio.motion.io import write_sto
    from symbio.motion.smoothing import quintic_spline

    rng = np.random.default_rng(5)
    x = np.sort(rng.uniform(0.0, 1.79, 60))
    y = np.sin(3 * x) + 0.3 * x**2
    xp = np.linspace(x[0], x[-1], 301)
    sto = write_sto(tmp_path / "c.sto", x, {"c": y}, linear=("c",))
    code = textwrap.dedent(f"""
        import json, opensim as osim
        osim.Logger.removeFileSink()
        splines = osim.GCVSplineSet(5, osim.Storage({str(sto)!r}))
        s = splines.get("c")
        def d(t, n):
            v = osim.Vector(1, t)
            if n == 0:
                return s.calcValue(v)
            order = osim.StdVectorInt()
            for _ in range(n):
                order.append(0)
            return s.calcDerivative(order, v)
        print(json.dumps({{"degree": osim.GCVSpline.safeDownCast(s).getDegree(),
                          "values": [[d(t, n) for t in {xp.tolist()!r}] for n in range(3)]}}))
    """)
    out = json.loads(_py("-c", code).stdout.strip().splitlines()[-1])
    assert out["degree"] == 5
    ours = quintic_spline(x, y)
    for n, theirs in enumerate(out["values"]):
        scale = np.max(np.abs(theirs))
        np.testing.assert_allclose(ours(xp, n), theirs, rtol=0, atol=1e-9 * scale)


def test_de_groote_curves_are_opensims():
    """symbio.model.muscle_curves.DeGroote2016 against OpenSim's DeGrooteFregly2016Muscle
    (its calc…Multiplier methods) at the same points."""
    from symbio.model.muscle_curves import DeGroote2016

    c = DeGroote2016()
    pts = {"L": np.linspace(0.25, 1.8, 57).tolist(), "V": np.linspace(-1, 1, 41).tolist(),
           "T": np.linspace(0.99, 1.06, 31).tolist()}
    code = textwrap.dedent(f"""
        import json, opensim as osim
        osim.Logger.removeFileSink()
        m = osim.DeGrooteFregly2016Muscle()
        p = {pts!r}
        print(json.dumps({{
            "fl": [m.calcActiveForceLengthMultiplier(x) for x in p["L"]],
            "fpe": [m.calcPassiveForceMultiplier(x) for x in p["L"]],
            "fv": [m.calcForceVelocityMultiplier(x) for x in p["V"]],
            "ft": [m.calcTendonForceMultiplier(x) for x in p["T"]],
            "strains": [m.get_passive_fiber_strain_at_one_norm_force(),
                        m.get_tendon_strain_at_one_norm_force()]}}))
    """)
    out = json.loads(_py("-c", code).stdout.strip().splitlines()[-1])
    assert out["strains"] == [c.passive_strain, c.tendon_strain]
    L, V, T = (np.array(pts[k]) for k in "LVT")
    np.testing.assert_allclose(c.active_force_length(L), out["fl"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(c.passive_force_length(L), out["fpe"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(c.force_velocity(V), out["fv"], rtol=0, atol=1e-14)
    np.testing.assert_allclose(c.tendon_force_length(T), out["ft"], rtol=0, atol=1e-13)
