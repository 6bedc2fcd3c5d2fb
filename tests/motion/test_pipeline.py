"""load_motion: read → angles → smoothing → Trajectory, from every source."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.formulations import formulation
from symbio.geometry.tree import natural_layout
from symbio.motion import (
    MotionError,
    load_motion,
    save_trajectory,
    synthetic_motion,
    synthetic_task,
    write_csv,
    write_markers,
    write_sto,
)
from tests.motion._util import chain, upper


def natural(traj):
    """(x, ẋ, ẍ) of the natural coordinates of ``traj``."""
    return formulation("natural", traj.model).coordinates(traj)


def test_synthetic_pipeline_close_to_exact_motion():
    model = upper()
    traj = load_motion(model, "synthetic")
    assert traj.synthetic and traj.n_frames == 360 and traj.notes.startswith("SYNTHETIC")
    assert "cubic splines" in traj.notes
    phi, phi_d, phi_dd, r, rd, rdd = synthetic_motion(model, traj.t)
    inner = (traj.t > 0.1) & (traj.t < 1.69)
    amp = np.abs(phi_dd).max(axis=0)
    assert np.all(np.abs(traj.phi - phi).max(axis=0) < 1e-6)
    assert np.all(np.abs(traj.phi_d - phi_d)[inner].max(axis=0) < 1e-4 * np.abs(phi_d).max(axis=0))
    assert np.all(np.abs(traj.phi_dd - phi_dd)[inner].max(axis=0) < 1e-3 * amp)
    assert np.all(np.abs(traj.phi_dd - phi_dd).max(axis=0) < 1e-2 * amp)
    assert np.abs(traj.r_S_dd - rdd)[inner].max() < 1e-3 * np.abs(rdd).max()


@pytest.mark.parametrize("suffix", [".csv", ".trc", ".c3d"])
def test_marker_files_give_the_same_trajectory(tmp_path, suffix):
    if suffix == ".c3d":
        pytest.importorskip("ezc3d")
    model = upper()
    ref = load_motion(model, "synthetic", output="samples")
    path = write_markers(tmp_path / f"m{suffix}", synthetic_task(model))
    got = load_motion(model, path, output="samples")
    assert got.synthetic and got.source == str(path)
    tol = 1e-5 if suffix == ".c3d" else 1e-12  # C3D is single precision
    np.testing.assert_allclose(got.phi, ref.phi, atol=tol)
    np.testing.assert_allclose(natural(got)[0], natural(ref)[0], atol=tol)


@pytest.mark.parametrize("suffix", [".sto", ".csv"])
def test_angle_files_and_save_trajectory(tmp_path, suffix):
    model = upper()
    ref = load_motion(model, "synthetic", output="samples", resample=1)
    path = save_trajectory(tmp_path / f"traj{suffix}", ref)
    assert "SYNTHETIC" in path.read_text()
    got = load_motion(model, path, output="samples", resample=1)
    assert got.synthetic
    np.testing.assert_allclose(got.phi, ref.phi, atol=1e-12)
    np.testing.assert_allclose(natural(got)[2], natural(ref)[2], atol=1e-9)
    np.testing.assert_allclose(got.r_S, ref.r_S, atol=1e-15)


def test_angle_csv_without_support_holds_nominal(tmp_path):
    model = upper()
    t = np.linspace(0, 1, 20)
    path = write_csv(tmp_path / "a.csv", t, {"S": 0.1 * t, "E": 0.5 + t}, True)
    traj = load_motion(model, path)
    assert np.all(traj.r_S == 0) and np.all(traj.r_S_dd == 0)
    assert np.allclose(traj.theta_d[:, 1], 1.0)  # a straight line is differentiated exactly
    assert "nominal" in traj.notes


def test_lowpass_helps_with_noisy_markers():
    model = upper()
    exact = synthetic_motion(model, np.linspace(0, 1.79, 360))[2]
    inner = slice(40, -40)
    err = {}
    for lp in (None, 4.0):
        tr = load_motion(model, "synthetic", noise_std=1e-3, seed=2, lowpass=lp)
        err[lp] = np.sqrt(np.mean((tr.phi_dd - exact)[inner] ** 2))
    assert err[4.0] < 0.2 * err[None]


def test_generic_chain_end_to_end():
    for model in (chain(False), chain(True)):
        traj = load_motion(model, "synthetic", frames=60)
        assert traj.phi.shape == (240, 3) and traj.synthetic
        assert natural_layout(traj.model).point_names == ["J1", "A_end", "J2", "C_end", "D_end"]
        assert natural(traj)[0].shape == (240, 10)


def test_fixed_support_rejects_moving_support_column(tmp_path):
    t = np.linspace(0, 1, 10)
    cols = {"J1": 0.1 * t, "J2": 0.2 + t, "J3": 0 * t, "B_x": 0.1 + 0.01 * t, "B_y": 1 + 0 * t}
    path = write_sto(tmp_path / "c.sto", t, cols, False, linear=("B_x", "B_y"))
    with pytest.raises(MotionError, match="fixed"):
        load_motion(chain(False), path)


def test_option_errors(tmp_path):
    model = upper()
    with pytest.raises(TypeError, match="unexpected"):
        load_motion(model, "synthetic", nosie_std=1.0)
    p = write_sto(tmp_path / "a.sto", np.linspace(0, 1, 5), {"S": np.zeros(5), "E": np.ones(5)})
    with pytest.raises(TypeError, match="synthetic"):
        load_motion(model, p, seed=3)
    with pytest.raises(MotionError, match="unknown motion file type"):
        load_motion(model, tmp_path / "a.xlsx")
