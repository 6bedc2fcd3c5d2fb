"""The command line reads one's own motion files as the Python API does (issue 12): frames
kept as the file gives them by default (``--frames input``), the paper's refit or a rate
on request; the angle unit, ignored columns and marker axes given as options."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import (
    MarkerData,
    Rate,
    load_motion,
    parse_frames,
    save_trajectory,
    synthetic_task,
)
from symbio.motion.formats.trc import write_trc

MODEL = load_model("upper_limb")
K = 123  # a frame count that no refit would give


@pytest.fixture(scope="module")
def motion(tmp_path_factory):
    """A .mot of the flexion task at K frames."""
    folder = tmp_path_factory.mktemp("motion")
    traj = load_motion(MODEL, "synthetic", frames=K, resample=1, output="samples")
    path = folder / "walk.mot"
    save_trajectory(path, traj)
    return path, traj


def _solve(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "symbio.cli", "solve", "upper_limb", "-q", *args],
        capture_output=True, text=True, cwd=cwd,
    )


def _times(csv_path):
    return np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=0)


def test_parse_frames():
    assert parse_frames("input") == (1, "samples")
    assert parse_frames("refit:4") == (4, "resampled")
    assert parse_frames(" rate:250.5 ") == (1, Rate(250.5))
    for bad in ("", "inputs", "input:2", "refit:0", "refit:2.5", "refit:", "rate:0",
                "rate:-5", "rate:nan", "rate:inf", "rate:x", "4", "rate:1.5e308", "rate:2e5"):
        with pytest.raises(ValueError, match="expected input, refit:N"):
            parse_frames(bad)


def test_rate_times_span_the_samples():
    t = np.linspace(0.3, 2.09, 359)
    out = Rate(100.0).times(t)
    assert out[0] == 0.3 and out[-1] <= 2.09 + 1e-12 and out.size == 180
    np.testing.assert_allclose(np.diff(out), 0.01, rtol=1e-9)


def test_a_file_keeps_its_frames_by_default(motion, tmp_path):
    path, traj = motion
    done = _solve("--motion", str(path), "-o", str(tmp_path / "r.csv"))
    assert done.returncode == 0, done.stderr
    t = _times(tmp_path / "r.csv")
    assert t.size == K
    file_t = np.loadtxt(path, skiprows=path.read_text().splitlines().index("endheader") + 2,
                        usecols=0)
    np.testing.assert_array_equal(t, file_t)  # the file's own times, to the bit


def test_the_papers_refit_and_a_rate_on_request(motion, tmp_path):
    path, traj = motion
    assert _solve("--motion", str(path), "--frames", "refit:4",
                  "-o", str(tmp_path / "a.csv")).returncode == 0
    t = _times(tmp_path / "a.csv")
    np.testing.assert_allclose(t, np.linspace(traj.t[0], traj.t[-1], 4 * K), rtol=0, atol=1e-12)
    assert _solve("--motion", str(path), "--frames", "rate:100",
                  "-o", str(tmp_path / "b.csv")).returncode == 0
    t = _times(tmp_path / "b.csv")
    np.testing.assert_allclose(np.diff(t), 0.01, rtol=1e-9)
    assert t[0] == traj.t[0] and t[-1] <= traj.t[-1]


def test_the_synthetic_task_keeps_the_papers_refit():
    done = _solve("--motion", "synthetic")
    assert done.returncode == 0 and "360 frames" in done.stdout  # K' = 4 K = 4 × 90


def test_a_bad_frames_value_exits_2(motion):
    done = _solve("--motion", str(motion[0]), "--frames", "refit:0")
    assert done.returncode == 2 and "--frames refit:0: expected input, refit:N" in done.stderr


def test_the_angle_unit_as_an_option(motion, tmp_path):
    path, _ = motion
    lines = [s for s in path.read_text().splitlines() if not s.startswith("inDegrees")]
    bare = tmp_path / "bare.mot"
    bare.write_text("\n".join(lines) + "\n")
    done = _solve("--motion", str(bare))
    assert done.returncode == 2 and "--in-degrees or --in-radians" in done.stderr
    good = _solve("--motion", str(bare), "--in-degrees", "-o", str(tmp_path / "d.csv"))
    assert good.returncode == 0, good.stderr
    ref = _solve("--motion", str(path), "-o", str(tmp_path / "r.csv"))
    assert ref.returncode == 0
    assert (tmp_path / "d.csv").read_text() == (tmp_path / "r.csv").read_text()
    wrong = _solve("--motion", str(bare), "--in-radians")
    assert wrong.returncode == 2 and "look like degrees" in wrong.stderr
    both = _solve("--motion", str(path), "--in-radians")
    assert both.returncode == 2 and "the header says inDegrees=yes but --in-radians" in both.stderr


def test_ignore_a_column(motion, tmp_path):
    path, _ = motion
    text = path.read_text().splitlines()
    end = text.index("endheader")
    head, cols, rows = text[:end + 1], text[end + 1], text[end + 2:]
    extra = tmp_path / "extra.mot"
    extra.write_text("\n".join(
        [*[s.replace("nColumns=5", "nColumns=6") for s in head], cols + "\tEMG_1",
         *[r + "\t0.5" for r in rows]]) + "\n")
    done = _solve("--motion", str(extra))
    assert done.returncode == 2 and "EMG_1" in done.stderr
    ok = _solve("--motion", str(extra), "--ignore", "EMG_1", "-o", str(tmp_path / "e.csv"))
    assert ok.returncode == 0, ok.stderr
    _solve("--motion", str(path), "-o", str(tmp_path / "r.csv"))
    assert (tmp_path / "e.csv").read_text() == (tmp_path / "r.csv").read_text()


def test_marker_axes_of_a_z_up_recording(tmp_path):
    """The model's y is the recording's Z: --axes X,Z reads it; the default is an error."""
    data = synthetic_task(MODEL)
    assert isinstance(data, MarkerData)
    zup = tmp_path / "zup.trc"
    write_trc(zup, data, axes=("X", "Z"))
    ref = tmp_path / "xy.trc"
    write_trc(ref, data, axes=("X", "Y"))
    a = _solve("--motion", str(zup), "--axes", "X,Z", "-o", str(tmp_path / "z.csv"))
    assert a.returncode == 0, a.stderr
    b = _solve("--motion", str(ref), "-o", str(tmp_path / "y.csv"))
    assert b.returncode == 0, b.stderr
    assert (tmp_path / "z.csv").read_text() == (tmp_path / "y.csv").read_text()
    assert _solve("--motion", str(zup)).returncode == 2
    bad = _solve("--motion", str(zup), "--axes", "X,W")
    assert bad.returncode == 2 and "--axes X,W" in bad.stderr


def test_quintic_splines_on_request(motion, tmp_path):
    """--spline quintic changes the accelerations (so the forces) and is stated in the
    sidecar; the default stays the paper's cubic splines."""
    import json

    path, _ = motion
    for kind in ("cubic", "quintic"):
        done = _solve("--motion", str(path), "--spline", kind, "-o", str(tmp_path / f"{kind}.csv"))
        assert done.returncode == 0, done.stderr
    default = _solve("--motion", str(path), "-o", str(tmp_path / "default.csv"))
    assert default.returncode == 0
    read = {k: np.loadtxt(tmp_path / f"{k}.csv", delimiter=",", skiprows=1,
                          usecols=range(2, 20)) for k in ("cubic", "quintic", "default")}
    np.testing.assert_array_equal(read["default"], read["cubic"])
    assert not np.array_equal(read["quintic"], read["cubic"])
    notes = json.loads((tmp_path / "quintic.csv.json").read_text())["motion"]["notes"]
    assert any("natural quintic splines (OpenSim's GCVSpline" in n for n in notes)
    bad = _solve("--spline", "linear")
    assert bad.returncode == 2 and "invalid choice: 'linear'" in bad.stderr
