"""Bad input gets a clear error, never a crash or a hang (issue 11).

Each case of the issue: before the fix it hung, grew without bound, gave a silently wrong
number, exited 1 with "internal error" or showed a traceback; now it exits with status 2
and one message naming the file, key or option and what was expected (or, where the
input is valid, it works). Commands run in-process through :func:`symbio.cli.main`
where they can (fast); OpenSim runs only in subprocesses (its bundled CasADi clashes with
ours).
"""

from __future__ import annotations

import builtins
import contextlib
import errno
import importlib.util
import math
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from symbio.cli import main
from symbio.model import ModelError, load_model, loads_model
from symbio.model.units import UnitError, check_quantity_text, to_si
from symbio.motion import MotionError, MotionWarning, load_motion, write_markers, write_sto
from symbio.motion.checks import check_motion
from symbio.motion.formats import _common
from symbio.motion.io import read_angles, read_markers
from symbio.motion.synthetic import synthetic_task

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "symbio" / "models"
UPPER = MODELS / "upper_limb.toml"
UPPER_TEXT = UPPER.read_text(encoding="utf-8")
HAS_EZC3D = importlib.util.find_spec("ezc3d") is not None
HAS_OPENSIM = importlib.util.find_spec("opensim") is not None  # found, not imported


@pytest.fixture(autouse=True)
def _elsewhere(tmp_path, monkeypatch):
    """Run in a fresh folder: no generated/<model> of the checkout to note as stale."""
    monkeypatch.chdir(tmp_path)


@contextlib.contextmanager
def within(seconds: float):
    """Fail (instead of hanging) when the block takes longer than ``seconds``."""

    def alarm(signum, frame):
        raise TimeoutError(f"took longer than {seconds} s: a hang")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def cli(capsys, *args, seconds: float = 60) -> tuple[int, str, str]:
    """``symbio ARGS`` in this process: (status, stdout, stderr), with no traceback and
    no "internal error" in any case."""
    with within(seconds):
        rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err, err
    assert "internal error" not in err, err
    return rc, out, err


def error_of(capsys, *args, seconds: float = 60) -> str:
    """The one-line error of a command that must exit with status 2."""
    rc, out, err = cli(capsys, *args, seconds=seconds)
    assert rc == 2, (rc, out, err)
    assert err.startswith("symbio: error: ") and err.count("\n") == 1, err
    return err


def model_file(tmp_path: Path, text: str, name: str = "m.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def replace_once(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def without_muscles(text: str) -> str:
    """The upper limb's text without its [muscles.*] tables."""
    parts, keep, skip = text.splitlines(keepends=True), [], False
    for line in parts:
        if line.startswith("["):
            skip = line.startswith("[muscles.")
        if not skip:
            keep.append(line)
    return "".join(keep)


# -- 1. hangs and runaway memory -------------------------------------------------------------

HANGING_QUANTITIES = [
    "10**10**10 kg",  # before: pint computes a number with ten billion digits, forever
    "9**9**9 kg",
    "2 kg**10**10",
    "1 kg^10^10",
    "(10**10)**(10**10) kg",
    "1 " + "kg*" * 40 + "kg",  # long: capped at 100 characters
]


@pytest.mark.parametrize("value", HANGING_QUANTITIES)
def test_quantity_strings_are_bounded(tmp_path, capsys, value):
    text = replace_once(UPPER_TEXT, 'mass = "3.2 kg"', f'mass = "{value}"')
    err = error_of(capsys, "check", model_file(tmp_path, text), seconds=10)
    assert "segments.S1.mass" in err and "a quantity is a number and a unit" in err


@pytest.mark.parametrize("key", ["unit", "variable_unit"])
def test_polynomial_units_are_bounded(tmp_path, capsys, key):
    text = UPPER_TEXT.replace(f'{key} = "mm"' if key == "unit" else f'{key} = "deg"',
                              f'{key} = "10**10**10 mm"', 1)
    err = error_of(capsys, "check", model_file(tmp_path, text), seconds=10)
    assert f"moment_arm.{key}" in err and "a unit is unit names" in err


VALID_QUANTITIES = [
    ("150 mm^2", "area", 0, 150e-6),
    ("0.75 MPa", "stress", 0, 0.75e6),
    ("9.81 m/s^2", "acceleration", 0, 9.81),
    ("9.81 m s**-2", "acceleration", 0, 9.81),
    ("0.035 kg m^2", "inertia", 0, 0.035),
    ("0.035 kg·m²", "inertia", 0, 0.035),
    ("0.035 kg*m**2", "inertia", 0, 0.035),
    ("25 mm", "length", 0, 0.025),
    ("-1.5e-2 m", "length", 0, -0.015),
    (".5 m", "length", 0, 0.5),
    ("90 deg", "angle", 0, math.pi / 2),
    ("65", "angle", 0, 65.0),
    ("3 µm", "length", 0, 3e-6),
    ("24.5 N", "force", 0, 24.5),
    ("1.0 mm/deg^3", "length", 3, 1e-3 * (180 / math.pi) ** 3),
    ("1 mm / (deg)**3", "length", 3, 1e-3 * (180 / math.pi) ** 3),
    ("2 kg/(m s^2)", "stress", 0, 2.0),
]


@pytest.mark.parametrize("value,dimension,power,si", VALID_QUANTITIES)
def test_every_form_a_model_writes_is_still_read(value, dimension, power, si):
    check_quantity_text(value)
    assert to_si(value, dimension, per_angle_power=power) == pytest.approx(si, rel=1e-12)


@pytest.mark.parametrize(
    "value,dimension",
    [("50 %", "angle"), ("25 mm/deg", "length"), ("3 kg rad", "mass")],
)
def test_angle_units_where_none_belong_are_an_error(value, dimension):
    """pint treats angles as dimensionless: '25 mm/deg' read as 25 mm was a silently wrong
    number."""
    with pytest.raises(UnitError, match="angle\\^"):
        to_si(value, dimension)


def test_bundled_models_still_load():
    for path in sorted(MODELS.glob("*.toml")):
        assert load_model(path).muscles


@pytest.mark.parametrize(
    "old,new,key",
    [
        ('length = "0.311 m"', "length = 1e308", "segments.S1.length"),
        ('length = "0.311 m"', "length = 1e-300", "segments.S1.length"),
        ('com = ["0.184 m", "-0.016 m"]', 'com = ["0.184 m", -1e300]', "segments.S1.com[1]"),
    ],
)
def test_numbers_that_overflow_are_an_error(tmp_path, capsys, old, new, key):
    """Before: a length of 1e308 m was valid, and `check` printed overflow warnings."""
    text = replace_once(UPPER_TEXT, old, new)
    err = error_of(capsys, "check", model_file(tmp_path, text))
    assert key in err and "magnitude" in err


def test_special_files_are_refused(tmp_path, capsys):
    fifo = tmp_path / "model.toml"
    os.mkfifo(fifo)
    err = error_of(capsys, "check", fifo, seconds=10)  # before: blocked forever
    assert "named pipe (FIFO), not a regular file" in err
    err = error_of(capsys, "check", "/dev/zero", seconds=10)  # before: read without end
    assert "/dev/zero: is a character device, not a regular file" in err
    err = error_of(capsys, "check", tmp_path)
    assert "is a directory" in err


def test_a_huge_model_file_is_refused(tmp_path, capsys):
    big = model_file(tmp_path, UPPER_TEXT + "# " + "x" * 2_000_000 + "\n")
    err = error_of(capsys, "check", big)
    assert "too large for a TOML model file: at most 1.0 MB" in err


def test_a_base_that_is_no_file_name(tmp_path, capsys):
    path = model_file(tmp_path, 'base = "upper_limb.toml\\u0000"\n')
    err = error_of(capsys, "check", path)
    assert "base" in err


def _sto(path: Path, t, columns, in_degrees=True) -> Path:
    write_sto(path, np.asarray(t, float), columns, in_degrees=in_degrees)
    return path


def _ok_columns(t):
    c = (1 - np.cos(2 * np.pi * t / t[-1])) / 2
    return {"S": np.deg2rad(30 * c), "E": np.deg2rad(10 + 110 * c)}


@pytest.mark.parametrize("suffix", [".sto", ".csv", ".trc", ".c3d"])
def test_special_motion_files_are_refused(tmp_path, suffix):
    if suffix == ".c3d" and not HAS_EZC3D:
        pytest.skip("ezc3d not installed")
    model = load_model("upper_limb")
    fifo = tmp_path / f"fifo{suffix}"
    os.mkfifo(fifo)
    zero = tmp_path / f"zero{suffix}"
    zero.symlink_to("/dev/zero")
    with within(10):
        with pytest.raises(MotionError, match="named pipe \\(FIFO\\), not a regular file"):
            load_motion(model, fifo, in_degrees=True)
        with pytest.raises(MotionError, match="character device, not a regular file"):
            load_motion(model, zero, in_degrees=True)


def test_solve_refuses_a_fifo_motion(tmp_path, capsys):
    fifo = tmp_path / "m.sto"
    os.mkfifo(fifo)
    err = error_of(capsys, "solve", "upper_limb", "--motion", fifo, "-q", seconds=20)
    assert "m.sto: is a named pipe (FIFO)" in err


def test_more_frames_than_the_limit_are_refused_before_they_are_parsed(tmp_path, capsys,
                                                                       monkeypatch):
    """Before: a 1,000,000-frame .sto grew past 14 GB before one frame was solved. Now a
    million frames are solved in chunks (tests/test_scale.py); beyond MAX_FRAMES a file is
    refused by its line count, before its rows are split (the limit lowered here so that
    the file stays small)."""
    monkeypatch.setattr(_common, "MAX_FRAMES", 1_000)
    monkeypatch.setattr(_common, "_HEADER_LINES", 10)
    n = 2_000
    path = tmp_path / "long.sto"
    body = "".join(f"{k / 100:.2f}\t10\t50\n" for k in range(n))
    path.write_text(
        f"long\nversion=1\nnRows={n}\nnColumns=3\ninDegrees=yes\nendheader\ntime\tS\tE\n"
        + body
    )
    err = error_of(capsys, "solve", "upper_limb", "--motion", path, "-q", seconds=30)
    assert "at most 1000 frames are read" in err and "split" in err


def test_frames_just_over_the_limit_are_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(_common, "MAX_FRAMES", 3_000)
    n = 3_001
    t = np.arange(n) / 100.0
    path = _sto(tmp_path / "over.sto", t, {"S": np.full(n, 0.3), "E": np.full(n, 1.0)})
    with pytest.raises(MotionError, match=f"{n} frames: at most 3000 frames"):
        read_angles(path, load_model("upper_limb"))
    monkeypatch.setattr(_common, "MAX_FRAMES", 3_001)  # at the limit: read
    assert read_angles(path, load_model("upper_limb")).t.size == n


def test_smoothing_does_not_multiply_the_frames_without_bound(tmp_path):
    t = np.linspace(0, 10, 20_000)
    path = _sto(tmp_path / "m.sto", t, _ok_columns(t))
    with pytest.raises(MotionError, match="frames after smoothing"):
        load_motion(load_model("upper_limb"), path, resample=101)  # 2,020,000 frames


def test_too_many_columns_are_refused(tmp_path):
    path = tmp_path / "wide.csv"
    names = [f"M{i}_x,M{i}_y" for i in range(600)]
    path.write_text("time," + ",".join(names) + "\n" + "\n".join(
        f"{k},{','.join(['0'] * 1200)}" for k in range(5)) + "\n")
    with pytest.raises(MotionError, match="at most 1000 columns"):
        read_markers(path)


# -- 2. silent wrong results ------------------------------------------------------------------


@pytest.mark.skipif(not HAS_EZC3D, reason="ezc3d not installed")
def test_a_truncated_c3d_file_is_an_error(tmp_path, capsys):
    """Before: 19 of 90 frames, solved, 'optimal'."""
    model = load_model("upper_limb")
    path = write_markers(tmp_path / "m.c3d", synthetic_task(model), units="mm")
    assert read_markers(path).n_frames == 90
    raw = path.read_bytes()
    for keep in (0.9, 0.5, 0.35):
        cut = tmp_path / f"cut{int(keep * 100)}.c3d"
        cut.write_bytes(raw[: int(len(raw) * keep)])
        with pytest.raises(MotionError, match="truncated C3D file|cannot read C3D"):
            read_markers(cut)
    cut = tmp_path / "cut50.c3d"
    err = error_of(capsys, "solve", "upper_limb", "--motion", cut, "-q")
    assert "truncated C3D file: its header declares 90 frames (1 to 90)" in err


@pytest.mark.skipif(not HAS_EZC3D, reason="ezc3d not installed")
def test_a_c3d_file_with_too_many_frames_is_refused(tmp_path, monkeypatch):
    monkeypatch.setattr(_common, "MAX_FRAMES", 500)
    model = load_model("upper_limb")
    n = 501
    data = synthetic_task(model, frames=n, duration=n / 100)
    path = write_markers(tmp_path / "long.c3d", data)
    with pytest.raises(MotionError, match=f"{n} frames: at most 500"):
        read_markers(path)


def _elbow_at_minus_30(tmp_path) -> Path:
    t = np.linspace(0, 1.79, 90)
    c = (1 - np.cos(2 * np.pi * t / 1.79)) / 2
    return _sto(tmp_path / "elbow.sto", t, {"S": np.deg2rad(30 * c),
                                            "E": np.deg2rad(-30 + 100 * c)})


def test_a_motion_outside_a_joint_range_is_an_error(tmp_path, capsys):
    """Before: an elbow at -30 deg (range 0..150 deg) was solved with extrapolated
    moment-arm polynomials."""
    path = _elbow_at_minus_30(tmp_path)
    model = load_model("upper_limb")
    with pytest.raises(MotionError) as info:
        load_motion(model, path)
    msg = str(info.value)
    assert "joint 'E' is at -30° in frame 1 of 90 (t = 0 s)" in msg
    assert "outside its range 0° to 150°" in msg and "--allow-out-of-range" in msg
    err = error_of(capsys, "solve", "upper_limb", "--motion", path, "-q")
    assert "joint 'E' is at -30°" in err


def test_allow_out_of_range_turns_it_into_a_warning(tmp_path, capsys):
    path = _elbow_at_minus_30(tmp_path)
    model = load_model("upper_limb")
    with pytest.warns(MotionWarning, match="joint 'E' is at -30°"):
        traj = load_motion(model, path, allow_out_of_range=True)
    assert np.degrees(traj.theta[:, 1].min()) < -29
    rc, out, err = cli(capsys, "solve", "upper_limb", "--motion", path, "-q",
                       "--allow-out-of-range", "--allow-infeasible", seconds=600)
    assert rc == 0, err
    assert "symbio: warning: " in err and "joint 'E' is at -30°" in err
    assert "RuntimeWarning" not in err and "MotionWarning" not in err


def test_the_synthetic_tasks_stay_within_the_ranges():
    """Every task of every bundled model (and the leg written from the README) passes the
    range check, with marker noise too (the task is checked, not its noise)."""
    for path in [*sorted(MODELS.glob("*.toml")), ROOT / "tests" / "data" / "leg.toml"]:
        model = load_model(path)
        lo = np.array([model.parent_joint(s.name).range[0] for s in model.segments])
        hi = np.array([model.parent_joint(s.name).range[1] for s in model.segments])
        for task in [t.name for t in getattr(model, "tasks", ())] or [None]:
            options = {} if task is None else {"task": task}
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                traj = load_motion(model, "synthetic", **options)
                load_motion(model, "synthetic", noise_std=2e-3, seed=1, **options)
            inside = np.all(traj.theta >= lo - 1e-6) and np.all(traj.theta <= hi + 1e-6)
            assert inside, (path.name, task)


def test_radians_in_a_degrees_file_are_an_error(tmp_path):
    """Before: radians in a file marked inDegrees=yes gave forces 57.3 times off."""
    t = np.linspace(0, 1.79, 90)
    cols = _ok_columns(t)
    path = _sto(tmp_path / "rad.sto", t, {k: np.deg2rad(v) for k, v in cols.items()})
    model = load_model("upper_limb")
    said = r"read as degrees \(inDegrees=yes\), but every angle .* within ±π"
    with pytest.raises(MotionError, match=said):
        load_motion(model, path)
    with pytest.warns(MotionWarning, match="look like radians"):
        # allowed: the values are then read as the (tiny) degrees the file says
        load_motion(model, path, allow_out_of_range=True)


def test_degrees_in_a_radians_file_are_an_error(tmp_path):
    t = np.linspace(0, 1.79, 90)
    cols = _ok_columns(t)
    path = _sto(tmp_path / "deg.sto", t, {k: np.rad2deg(v) for k, v in cols.items()},
                in_degrees=False)
    with pytest.raises(MotionError, match=r"read as radians \(inDegrees=no\), but the angle is 11"):
        load_motion(load_model("upper_limb"), path)


def test_a_correct_file_in_either_unit_passes(tmp_path):
    t = np.linspace(0, 1.79, 90)
    cols = _ok_columns(t)
    model = load_model("upper_limb")
    for deg in (True, False):
        path = _sto(tmp_path / f"ok{deg}.sto", t, cols, in_degrees=deg)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            data = read_angles(path, model)
            check_motion(model, data)
            load_motion(model, path)


# -- 3. exit 1 "internal error" or tracebacks where exit 2 belongs ---------------------------


def test_a_model_without_muscles(tmp_path, capsys):
    """Valid for `check` and `equations` (inverse dynamics); before: compile, solve and
    study exited 1 with "internal error: ShapeError", and so did `equations`."""
    path = model_file(tmp_path, without_muscles(UPPER_TEXT))
    assert cli(capsys, "check", path)[0] == 0
    rc, out, _ = cli(capsys, "equations", path, "--matrix", "mass_matrix")
    assert rc == 0 and "mass_matrix" in out
    for args in (["compile", path, "-o", tmp_path / "pkg", "-q"], ["solve", path, "-q"],
                 ["study", "costs", path, "-o", tmp_path / "r"],
                 ["reproduce", "--model", path, "-o", tmp_path / "r"]):
        err = error_of(capsys, *args)
        assert "has no muscles" in err and "[muscles.NAME]" in err


def test_points_that_coincide_within_the_range(tmp_path, capsys):
    """Before: `check` printed '+nan' moment arms and leaked a RuntimeWarning."""
    head = UPPER_TEXT[: UPPER_TEXT.index("[muscles.")]
    cases = [('["0.311 m", "0 m"]', '["0 m", "0 m"]'),  # both at the elbow centre, always
             ('["0.261 m", "0 m"]', '["0 m", "0.05 m"]')]  # 50 mm from it: meet at 90°
    for origin, at in cases:
        text = head + (
            '[muscles.m1]\npcsa = "150 mm^2"\n[muscles.m1.path]\ntype = "points"\n'
            f'origin = {{ body = "S1", at = {origin} }}\n'
            f'insertion = {{ body = "S2", at = {at} }}\n'
        )
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            err = error_of(capsys, "check", model_file(tmp_path, text))
        assert "muscles.m1.path.insertion" in err and "meet inside the joints' ranges" in err
        assert "nan" not in err


def test_points_that_meet_when_a_conditional_point_drops_out(tmp_path, capsys):
    """Origin and insertion meet at 90° of the elbow, where the via point between them is
    out of the path (active only below 60°): the piece they then form is checked too."""
    head = UPPER_TEXT[: UPPER_TEXT.index("[muscles.")]
    via = ('via = [ { body = "S1", at = ["0.2 m", "0.03 m"], '
           'active = { joint = "E", range = ["0 deg", "60 deg"] } } ]\n')
    text = head + (
        '[muscles.m1]\npcsa = "150 mm^2"\n[muscles.m1.path]\ntype = "points"\n'
        'origin = { body = "S1", at = ["0.261 m", "0 m"] }\n' + via
        + 'insertion = { body = "S2", at = ["0 m", "0.05 m"] }\n'
    )
    err = error_of(capsys, "check", model_file(tmp_path, text))
    assert "muscles.m1.path.insertion" in err and "meet inside the joints' ranges" in err
    assert "with via[0] out of the path" in err
    always = text.replace('range = ["0 deg", "60 deg"]', 'range = ["-180 deg", "180 deg"]')
    assert cli(capsys, "check", model_file(tmp_path, always))[0] == 0  # never drops out


def test_points_that_meet_outside_the_range_are_fine(tmp_path, capsys):
    head = UPPER_TEXT[: UPPER_TEXT.index("[muscles.")]
    text = head + (
        '[muscles.m1]\npcsa = "150 mm^2"\n[muscles.m1.path]\ntype = "points"\n'
        'origin = { body = "S1", at = ["0.261 m", "0 m"] }\n'
        'insertion = { body = "S2", at = ["0.0492 m", "0.00868 m"] }\n'  # would meet at 170°
    )
    rc, out, _ = cli(capsys, "check", model_file(tmp_path, text))
    assert rc == 0 and "nan" not in out


@pytest.mark.parametrize(
    "args,phrase",
    [
        (["--reserve", "0"], "--reserve 0: expected the reserve actuators' cost weight"),
        (["--reserve", "-1"], "--reserve -1: expected"),
        (["--reserve", "nan"], "--reserve nan: expected"),
        (["--reserve", "inf"], "--reserve inf: expected"),
        (["--seed", "-1"], "--seed -1: expected an integer >= 0"),
        (["--noise", "nan"], "--noise must be >= 0"),
        (["--lowpass", "inf"], "--lowpass > 0"),
    ],
)
def test_solve_option_values(capsys, args, phrase):
    """Before: --reserve 0|-1|nan and --seed -1 exited 1 with "internal error"."""
    assert phrase in error_of(capsys, "solve", "upper_limb", "-q", *args)


@pytest.mark.parametrize(
    "posture,phrase",
    [("E=nan", "expected a finite angle"), ("E=-30", "outside the joint's range 0..150 deg")],
)
def test_check_posture_values(capsys, posture, phrase):
    assert phrase in error_of(capsys, "check", "upper_limb", "--posture", posture)


@pytest.mark.parametrize(
    "args,phrase",
    [
        (["costs", "--P", "0"], "--p 0: expected a highest power of 1 or more"),
        (["costs", "--p", "0"], "--p 0: expected a highest power of 1 or more"),
        (["montecarlo", "--samples", "0"], "--samples 0: expected 1 or more"),
        (["montecarlo", "--samples", "-5"], "--samples -5: expected 1 or more"),
        (["montecarlo", "--seed", "-1", "--samples", "2"], "--seed -1: expected an integer"),
        (["montecarlo", "--samples", "2", "--perturb", "foo=bar"],
         "perturbation 'foo=bar': 'bar' is neither a distribution nor a scale"),
        (["montecarlo", "--samples", "2", "--perturb", "m4_A=normal:0.1:rel"],
         "unexpected 'rel'"),
        (["montecarlo", "--samples", "2", "--perturb", "m4_A=-0.1"], "finite and >= 0"),
    ],
)
def test_study_option_values(tmp_path, capsys, args, phrase):
    err = error_of(capsys, "study", args[0], "upper_limb", "-o", tmp_path / "r", *args[1:])
    assert phrase in err


def test_an_unreachable_scheduler_is_an_error(tmp_path, capsys, monkeypatch):
    """Before: exit 1, "internal error: OSError: Timed out trying to connect"."""
    pytest.importorskip("dask.distributed")
    import symbio.studies.montecarlo as mc

    monkeypatch.setattr(mc, "SCHEDULER_TIMEOUT", 2.0)
    for address in ("tcp://127.0.0.1:1", "no-such-scheme://x", "nonsense"):
        err = error_of(capsys, "study", "montecarlo", "upper_limb", "-o", tmp_path / "r",
                       "--samples", "2", "--scheduler", address, seconds=60)
        assert f"--scheduler '{address}': cannot reach a Dask scheduler there" in err


def test_osim_outputs_into_a_missing_folder(tmp_path, capsys):
    """Before: an OpenSim exception several lines long (export) or a traceback (import)."""
    missing = tmp_path / "no" / "such"
    err = error_of(capsys, "export-osim", "upper_limb_points", "-o", missing / "m.osim")
    assert f"no such folder {missing}/" in err
    osim = tmp_path / "m.osim"
    osim.write_text("<OpenSimDocument/>\n")
    err = error_of(capsys, "import-osim", osim, "-o", missing / "m.toml")
    assert f"no such folder {missing}/" in err
    err = error_of(capsys, "import-osim", tmp_path / "none.osim", "-o", tmp_path / "m.toml")
    assert "none.osim: no such file" in err
    err = error_of(capsys, "import-osim", osim, "-o", tmp_path / "m.toml", "--sigma-max", "0")
    assert "--sigma-max 0: expected a stress > 0" in err


def test_a_package_folder_with_a_dot(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = cli(capsys, "compile", "upper_limb", "-o", "a.b", "--coords", "joint",
                     "--no-build", "-q", seconds=600)
    assert rc == 0, err
    rc, out, err = cli(capsys, "solve", "upper_limb", "--kernels", "a.b", "--coords", "joint",
                       "-q", seconds=600)
    assert rc == 0, err
    assert "optimal 360" in out


def test_output_paths_that_are_too_long(tmp_path, capsys):
    """'File name too long' (ENAMETOOLONG) is an OSError like any other: exit 2 naming the
    output (the model name itself is limited to 64 characters, see symbio.model.names)."""
    long = tmp_path / ("x" * 300)
    err = error_of(capsys, "compile", "upper_limb", "-o", long, "--coords", "joint", "-q",
                   "--no-build", seconds=600)
    assert "File name too long" in err
    err = error_of(capsys, "solve", "upper_limb", "-q", "-o", f"{long}.csv", seconds=600)
    assert "File name too long" in err


@pytest.fixture
def read_only(tmp_path, monkeypatch):
    """A folder whose writes fail as on a read-only file system (EROFS, which is not a
    PermissionError): every open for writing, mkdir and rename into it."""
    ro = tmp_path / "ro"
    ro.mkdir()
    inside = str(ro.resolve())

    def under(path) -> bool:
        try:
            return os.path.abspath(os.fspath(path)).startswith(inside)
        except TypeError:  # a file descriptor
            return False

    def fail(path):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), os.fspath(path))

    real_open, real_os_open, real_mkdir = builtins.open, os.open, os.mkdir
    real_replace, real_rename = os.replace, os.rename

    def open_(file, mode="r", *a, **k):
        if under(file) and any(c in mode for c in "wax+"):
            fail(file)
        return real_open(file, mode, *a, **k)

    def os_open(path, flags, *a, **k):
        if under(path) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
            fail(path)
        return real_os_open(path, flags, *a, **k)

    def guard(real):
        def call(src, dst, *a, **k):
            if under(dst):
                fail(dst)
            return real(src, dst, *a, **k)
        return call

    monkeypatch.setattr(builtins, "open", open_)
    monkeypatch.setattr(os, "open", os_open)
    monkeypatch.setattr(os, "mkdir", lambda p, *a, **k: fail(p) if under(p) else real_mkdir(
        p, *a, **k))
    monkeypatch.setattr(os, "replace", guard(real_replace))
    monkeypatch.setattr(os, "rename", guard(real_rename))
    return ro


def test_a_read_only_file_system(read_only, capsys):
    err = error_of(capsys, "compile", "upper_limb", "-o", read_only / "pkg", "--coords",
                   "joint", "--no-build", "-q", seconds=600)
    assert "Read-only file system" in err
    err = error_of(capsys, "solve", "upper_limb", "-q", "-o", read_only / "r.csv", seconds=600)
    assert "Read-only file system" in err


def test_numbers_in_messages_are_plain(tmp_path):
    """Before: 'expected a positive mass, got np.float64(-0.4)'."""
    from symbio.model.operations import set_parameter
    from symbio.motion.data import check_time

    model = load_model("upper_limb")
    with pytest.raises(ModelError) as info:
        set_parameter(model, "segments.S1.mass", np.float64(-0.40))
    assert "got -0.4" in str(info.value) and "np." not in str(info.value)
    with pytest.raises(MotionError) as info:
        check_time(np.array([0.0, 0.5, 0.4]))
    assert "t = 0.4 after 0.5" in str(info.value) and "np." not in str(info.value)


def test_messages_stay_one_line(tmp_path):
    """A key or value echoed from a file cannot break the message into lines."""
    with pytest.raises(ModelError) as info:
        loads_model(UPPER_TEXT + '\n["a\\nsymbio: OK"]\nx = 1\n')
    assert "\n" not in str(info.value) and "a\\nsymbio: OK" in str(info.value)


def test_a_closed_pipe_is_not_an_error():
    done = subprocess.run(
        f"{sys.executable} -m symbio.cli check upper_limb | head -1",
        shell=True, capture_output=True, text=True, cwd=ROOT, timeout=120,
    )
    assert done.stdout.startswith("model upper_limb") and done.stderr == ""


# -- OpenSim must not leave opensim.log in the working directory -------------------------------


@pytest.mark.skipif(not HAS_OPENSIM, reason="opensim not installed")
def test_opensim_runs_leave_no_log_file(tmp_path):
    """Every subprocess entry point (export, import, probe, static optimization) removes
    OpenSim's file sink before anything logs. Run in a fresh working directory; opensim is
    never imported in this process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}

    def run(*args):
        done = subprocess.run([sys.executable, "-m", *map(str, args)], cwd=tmp_path,
                              capture_output=True, text=True, timeout=600, env=env)
        assert done.returncode == 0, done.stderr[-3000:]
        assert not (tmp_path / "opensim.log").exists(), args
        return done

    run("symbio.cli", "export-osim", "upper_limb_points", "-o", "m.osim")
    run("symbio.opensim.export", MODELS / "upper_limb_points.toml", "m2.osim")
    run("symbio.cli", "import-osim", "m.osim", "-o", "back.toml")
    (tmp_path / "postures.json").write_text('[{"S": 0.5, "E": 1.0}]')
    run("symbio.opensim.probe", "m.osim", "postures.json", "probe.json")
    traj = load_motion(load_model("upper_limb_points"), "synthetic")
    write_sto(tmp_path / "motion.mot", traj.t,
              {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)}, in_degrees=True)
    run("symbio.opensim.static_opt", "m.osim", "motion.mot", "so")
    # the check itself sees a log file when OpenSim does write one
    probe = ("import opensim as o; m = o.Model(); m.setName('x'); m.printToXML('x.osim'); "
             "o.Logger.setLevelString('info'); o.Model('x.osim')")
    subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True,
                   timeout=300)
    assert (tmp_path / "opensim.log").exists()
