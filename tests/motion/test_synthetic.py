"""The SYNTHETIC task standing in for seed 004's unavailable recording."""

from __future__ import annotations

import math

import numpy as np
import pytest

from symbio.geometry.tree import relative_from_absolute
from symbio.motion import (
    SYNTHETIC_NOTE,
    angles_from_markers,
    joint_profiles,
    synthetic_motion,
    synthetic_task,
    synthetic_trajectory,
    write_markers,
)
from tests.motion._util import chain, upper


def test_labelled_and_timed_as_seed004():
    d = synthetic_task(upper())
    assert d.synthetic and d.source == "synthetic"
    assert d.notes.startswith(SYNTHETIC_NOTE)
    assert d.n_frames == 90 and d.t[0] == 0.0 and d.t[-1] == 1.79
    np.testing.assert_array_equal(d.t, np.linspace(0, 1.79, 90))
    assert sorted(d.markers) == ["E", "S", "W"]
    assert synthetic_trajectory(upper()).synthetic
    # the task's K = 90 applies unless frames are given
    assert synthetic_task(upper(), frames=None).n_frames == 90
    assert synthetic_task(upper(), frames=46).n_frames == 46


def test_flexion_extension_task():
    model = upper()
    traj = synthetic_trajectory(model)
    th = np.degrees(traj.theta)  # columns S, E
    assert traj.joint_names == ["S", "E"]
    assert (
        np.isclose(th[0, 1], 10)
        and np.isclose(th[-1, 1], 10)
        and np.isclose(th[:, 1].max(), 120, atol=0.1)
    )
    assert np.isclose(th[0, 0], 0) and np.isclose(th[:, 0].max(), 30, atol=0.1)
    drift = np.linalg.norm(synthetic_task(model).markers["S"] - model.support.position, axis=1)
    assert 1e-3 < drift.max() < 1e-2  # a few mm
    assert np.allclose(traj.phi_d[0], 0) and np.allclose(traj.phi_d[-1], 0, atol=1e-12)


@pytest.mark.parametrize("model", [upper, lambda: chain(False), lambda: chain(True)])
def test_stays_inside_joint_ranges(model):
    model = model()
    theta = relative_from_absolute(
        model, angles_from_markers(model, synthetic_task(model)).absolute(model)
    )
    names = [model.parent_joint(s.name).name for s in model.segments]
    for i, n in enumerate(names):
        lo, hi = model.joint(n).range
        assert lo <= theta[:, i].min() and theta[:, i].max() <= hi
        assert np.ptp(theta[:, i]) > 0.05  # every joint moves


def test_profiles_and_range_check():
    model = chain()
    prof = joint_profiles(model)
    assert set(prof) == {"J1", "J2", "J3"}
    with pytest.raises(ValueError, match="leaves its range"):
        joint_profiles(upper(), {"E": (0.1, math.radians(170))})
    t = np.linspace(0, 1, 21)  # the peak at t = 0.5 is a sample
    phi, phi_d, phi_dd, *_ = synthetic_motion(
        upper(), t, profiles={"S": (0.0, 0.2), "E": (0.5, 1.0)}
    )
    assert np.isclose(phi[:, 1].max(), 1.2, atol=1e-3)


def test_noise_is_seeded_and_reproducible():
    model = upper()
    clean = synthetic_task(model)
    a = synthetic_task(model, noise_std=2e-3, seed=7)
    b = synthetic_task(model, noise_std=2e-3, seed=7)
    c = synthetic_task(model, noise_std=2e-3, seed=8)
    np.testing.assert_array_equal(a.markers["W"], b.markers["W"])
    assert not np.allclose(a.markers["W"], c.markers["W"])
    err = np.concatenate([(a.markers[n] - clean.markers[n]).ravel() for n in clean.markers])
    assert 0.8 * 2e-3 < err.std() < 1.2 * 2e-3
    assert "noise std 0.002 m, seed 7" in a.notes
    with pytest.raises(ValueError):
        synthetic_task(model, noise_std=-1.0)


@pytest.mark.parametrize("suffix", [".csv", ".trc", ".c3d"])
def test_saved_files_say_synthetic(tmp_path, suffix):
    if suffix == ".c3d":
        pytest.importorskip("ezc3d")
    path = write_markers(tmp_path / f"task{suffix}", synthetic_task(upper()))
    if suffix != ".c3d":
        head = "\n".join(path.read_text().splitlines()[:6])
        assert "SYNTHETIC: stands in for the recorded motion of seed 004" in head
    from symbio.motion import read_markers

    assert read_markers(path).synthetic
