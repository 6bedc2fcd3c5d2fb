"""Motions given as formulas of time (``.toml``, symbio.motion.formats.formulas): exact
angles, velocities and accelerations; a formula is data, never code (issue 12)."""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import MotionError, load_motion, save_trajectory
from symbio.motion.formats.formulas import formula, read_formulas
from symbio.solve import solve_motion

MODEL = load_model("upper_limb")
FLEXION = """\
[motion]
description = "the flexion task as formulas"
duration = 1.79
rate = 200
in_degrees = true

[motion.angles]
S = "30 * (1 - cos(2*pi*t/1.79)) / 2"
E = "10 + 110 * (1 - cos(2*pi*t/1.79)) / 2"
"""


def _file(tmp_path: Path, text: str = FLEXION, name: str = "m.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_angles_and_their_derivatives_are_exact(tmp_path):
    traj = load_motion(MODEL, _file(tmp_path))
    n = 359  # 0 … 1.79 s at 200 Hz
    t = np.arange(n) / 200.0
    np.testing.assert_array_equal(traj.t, t)
    w = 2 * np.pi / 1.79
    amp = np.deg2rad(np.array([30.0, 110.0]))
    theta = np.deg2rad([0.0, 10.0]) + amp * (1 - np.cos(w * t[:, None])) / 2
    theta_d = amp * w * np.sin(w * t[:, None]) / 2
    theta_dd = amp * w**2 * np.cos(w * t[:, None]) / 2
    for got, want in ((traj.theta, theta), (traj.theta_d, theta_d), (traj.theta_dd, theta_dd)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert "given as formulas of t (degrees)" in traj.notes and "exact" in traj.notes


def test_solved_as_the_same_motion_written_with_its_rates(tmp_path):
    traj = load_motion(MODEL, _file(tmp_path))
    mot = save_trajectory(tmp_path / "same.mot", traj, rates=True)
    a, b = solve_motion(MODEL, traj), solve_motion(MODEL, mot)
    assert (a.status == "optimal").all() and (b.status == "optimal").all()
    np.testing.assert_allclose(a.force, b.force, rtol=0, atol=1e-9 * a.force_max.max())


def test_radians_joint_coordinates_and_constants(tmp_path):
    text = """\
[motion]
duration = 1.0
rate = 10
start = 0.5
in_degrees = false
[motion.angles]
S = 0.3
E = "1.2 + 0.1*sin(t)**2"
"""
    data = read_formulas(_file(tmp_path, text), MODEL)
    np.testing.assert_allclose(data.t, 0.5 + np.arange(11) / 10)
    traj = load_motion(MODEL, _file(tmp_path, text))
    np.testing.assert_allclose(traj.theta[:, 0], 0.3)
    np.testing.assert_allclose(traj.theta_dd[:, 1], 0.2 * np.cos(2 * traj.t), atol=1e-12)


@pytest.mark.parametrize("bad", [
    "__import__('os').system('touch HACKED')",
    "t.__class__",
    "(lambda: 1)()",
    "open('x')",
    "'text'",
    "[t, t]",
    "t if t else 1",
    "sin(t, 2)",
    "sin(x=t)",
    "True",
    "x + 1",
    "eval('1')",
    "sin",
    "t; 1",
    "",
])
def test_a_formula_is_never_code(tmp_path, bad, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(MotionError, match="angles.E"):
        formula(bad, key="angles.E")
    assert not (tmp_path / "HACKED").exists()


def test_formulas_that_overflow_are_errors_not_hangs(tmp_path):
    def stop(*_):
        raise TimeoutError("the formula hung")

    old = signal.signal(signal.SIGALRM, stop)
    signal.alarm(20)
    try:
        for text, what in (("10**10**10", "not a finite real number"),
                           ("1e999", "not a finite real number"),
                           ("log(t - 1)", "not finite at t = 0.0 s"),
                           ("t" + "*t" * 400, None)):
            body = FLEXION.replace('"10 + 110 * (1 - cos(2*pi*t/1.79)) / 2"', repr(text))
            path = _file(tmp_path, body)
            if what is None:
                with pytest.raises(MotionError, match="nesting too deep"):
                    load_motion(MODEL, path)
                continue
            with pytest.raises(MotionError, match=what):
                read_formulas(path, MODEL)
        with pytest.raises(MotionError, match="at most 1000 characters"):
            formula("t+" * 600 + "t", key="angles.E")
        with pytest.raises(MotionError, match="nesting too deep"):
            formula("-" * 150 + "t", key="angles.E")
        with pytest.raises(MotionError, match="not a formula"):  # Python's parser says so
            formula("(" * 300 + "t" + ")" * 300, key="angles.E")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize(("change", "message"), [
    (("in_degrees = true\n", ""), "motion.in_degrees: missing"),
    (("rate = 200", "rate = -1"), "motion.rate: expected a positive number"),
    (("rate = 200", 'rate = "fast"'), "motion.rate: expected a positive number"),
    (("duration = 1.79", "duration = 1.79\nspeed = 2"), "unknown key(s) speed"),
    (('S = "', 'wrist = "'), "wrist"),
    (("[motion]", "[motions]"), "one table, [motion]"),
    (("rate = 200", "rate = 2e6"), "at most 2000000 frames"),
    (('E = "10 + 110', 'E = "-40 + 110'), "range"),
])
def test_bad_formula_files_name_the_key(tmp_path, change, message):
    path = _file(tmp_path, FLEXION.replace(*change))
    with pytest.raises(MotionError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):
        load_motion(MODEL, path)


def test_the_command_line_solves_a_formula_motion(tmp_path, capsys):
    from symbio.cli import main

    path = _file(tmp_path)
    assert main(["solve", "upper_limb", "--motion", str(path), "-q",
                 "-o", str(tmp_path / "r.csv")]) == 0
    assert "359 frames" in capsys.readouterr().out
    for extra in (["--spline", "quintic"], ["--lowpass", "6"], ["--frames", "rate:100"]):
        assert main(["solve", "upper_limb", "--motion", str(path), "-q", *extra]) == 2
        err = capsys.readouterr().err
        assert "used exactly, at its own frames" in err and extra[0] in err


@pytest.mark.parametrize(("text", "message"), [
    ("2.0**2.0**2.0**2.0**2.0**2.0", "not a finite real number"),  # hung in SymPy before
    ("sin(2.0**1e6)", "not a finite real number"),
    ("sin(" * 40 + "t" + ")" * 40, "nested more than 8 deep"),  # derivatives grow as n³
    ("9" * 400, "not a finite real number"),  # an int too large for a float
    ("0.3 + sqrt(-1.0)*t**3", "not a finite real number"),  # was solved as S = 0.3
    ("0.1*sqrt(-1.0)*t", "not a finite real number"),
    ("log(0.0) + t", "not a finite real number"),
])
def test_constant_parts_are_computed_in_floats(text, message):
    import time

    start = time.perf_counter()
    with pytest.raises(MotionError, match=message):
        formula(text, key="angles.E")
    assert time.perf_counter() - start < 5


def test_names_are_checked_before_anything_is_computed(tmp_path):
    """Before: 20 unknown names over 2,000,000 frames took 1.1 GB before the error."""
    import resource

    text = ("[motion]\nduration = 9999\nrate = 200\nin_degrees = true\n[motion.angles]\n"
            + "".join(f'a{i} = "t"\n' for i in range(20)))
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(MotionError, match="unknown column"):
        read_formulas(_file(tmp_path, text), MODEL)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # kB
    huge = FLEXION.replace("duration = 1.79", "duration = 1e300").replace(
        "rate = 200", "rate = 1e300")
    with pytest.raises(MotionError, match="at most 2000000 frames"):
        read_formulas(_file(tmp_path, huge), MODEL)


def test_an_exact_motion_keeps_its_own_frames(tmp_path, capsys):
    from symbio.cli import main

    path = _file(tmp_path)
    assert main(["solve", "upper_limb", "--motion", str(path), "-q", "--frames",
                 "refit:4"]) == 2
    assert "used exactly at its own frames" in capsys.readouterr().err
    assert main(["solve", "upper_limb", "--motion", str(path), "-q", "--frames",
                 "input"]) == 0
