"""Issue 12's scenario, end to end from the command line: a leg model written from the
docs alone (tests/data/leg.toml) with its joints' OpenSim coordinate names, an
OpenSim-named .mot (knee flexion positive, ankle 0 at neutral) read through them, solved
keeping the input frames, read back with a bare pandas.read_csv, plotted, drawn, and
studied with --motion."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import load_motion, save_trajectory

pytestmark = pytest.mark.slow
DATA = Path(__file__).resolve().parent / "data"
NEUTRAL_ANKLE = 65.0  # deg: the leg's foot line from the shank in standing (leg.toml)
NAMES = {
    "hip": 'coordinates = ["hip_flexion_r"]',
    "knee": 'coordinates = [{ name = "knee_angle_r", sign = -1 }]',
    "ankle": f'coordinates = [{{ name = "ankle_angle_r", offset = "{NEUTRAL_ANKLE} deg" }}]',
}


def _cli(*args, cwd):
    done = subprocess.run([sys.executable, "-m", "symbio.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


@pytest.fixture(scope="module")
def leg(tmp_path_factory):
    work = tmp_path_factory.mktemp("leg")
    text = (DATA / "leg.toml").read_text(encoding="utf-8")
    for joint, line in NAMES.items():
        text = text.replace(f"[joints.{joint}]\n", f"[joints.{joint}]\n{line}\n", 1)
    (work / "leg.toml").write_text(text, encoding="utf-8")
    model = load_model(work / "leg.toml")
    traj = load_motion(model, "synthetic", frames=87, resample=1, output="samples")
    ours = work / "ours.mot"
    save_trajectory(ours, traj)
    # the same motion as OpenSim writes it: its coordinate names and conventions
    lines = ours.read_text().splitlines()
    k = lines.index("endheader") + 1
    cols = lines[k].split("\t")
    assert cols[:4] == ["time", "hip", "knee", "ankle"]
    rows = []
    for line in lines[k + 1:]:
        v = [float(x) for x in line.split("\t")]
        v[2], v[3] = -v[2], v[3] - NEUTRAL_ANKLE
        rows.append("\t".join(repr(x) for x in v))
    opensim = work / "walk_IK.mot"
    opensim.write_text("\n".join(
        [*lines[:k], "\t".join(["time", "hip_flexion_r", "knee_angle_r", "ankle_angle_r",
                                *cols[4:]]), *rows]) + "\n")
    return work, model, traj


def test_the_leg_from_its_opensim_motion_to_a_spreadsheet(leg):
    pd = pytest.importorskip("pandas")
    work, model, traj = leg
    _cli("solve", "leg.toml", "--motion", "walk_IK.mot", "-o", "r.csv", "-q", cwd=work)
    frame = pd.read_csv(work / "r.csv")
    assert len(frame) == 87  # the file's frames
    np.testing.assert_allclose(frame["time"], traj.t, rtol=0, atol=1e-12)
    for i, j in enumerate(("hip", "knee", "ankle")):
        np.testing.assert_allclose(frame[f"theta_{j}"], traj.theta[:, i], atol=1e-9)
    assert (frame["status"] == "optimal").all()
    # the same motion in symbio's own names gives the same numbers
    _cli("solve", "leg.toml", "--motion", "ours.mot", "-o", "ours.csv", "-q", cwd=work)
    same = pd.read_csv(work / "ours.csv")
    np.testing.assert_allclose(frame.drop(columns="status"), same.drop(columns="status"),
                               rtol=1e-9, atol=1e-9)
    assert math.isclose(float(frame["theta_ankle"].mean()), float(traj.theta[:, 2].mean()))


def test_the_leg_plotted_drawn_and_studied(leg):
    work, _, _ = leg
    _cli("solve", "leg.toml", "--motion", "walk_IK.mot", "-o", "r.csv", "-q", cwd=work)
    _cli("plot", "r.csv", "-o", "r.svg", cwd=work)
    assert (work / "r.svg").read_bytes().startswith(b"<?xml")
    _cli("draw", "leg.toml", "--posture", "knee=-60", "-o", "leg.png", cwd=work)
    assert (work / "leg.png").read_bytes().startswith(b"\x89PNG")
    _cli("draw", "leg.toml", "--motion", "walk_IK.mot", "-o", "leg.gif", cwd=work)
    assert (work / "leg.gif").read_bytes()[:3] == b"GIF"
    done = _cli("study", "costs", "leg.toml", "--motion", "walk_IK.mot", "--p", "2",
                "-o", "study", "-q", cwd=work)
    assert "§6.4" in done.stdout
    rows = (work / "study" / "costs.csv").read_text().splitlines()
    assert len([r for r in rows if r and r[0].isdigit()]) == 87
