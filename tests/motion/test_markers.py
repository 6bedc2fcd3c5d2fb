"""Angles from markers: exact for noiseless data, clean errors otherwise."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from symbio.motion import (
    MarkerData,
    MotionError,
    angles_from_markers,
    fit_rotation,
    segment_markers,
    synthetic_task,
    synthetic_trajectory,
)
from tests.motion._util import chain, upper


def test_usable_markers_of_upper_limb():
    m = upper()
    assert segment_markers(m, "S1") == [("S", (0.0, 0.0)), ("E", (0.311, 0.0))]
    assert segment_markers(m, "S2") == [("E", (0.0, 0.0)), ("W", (0.295, 0.0))]


@pytest.mark.parametrize("model", [upper, lambda: chain(False), lambda: chain(True)])
def test_noiseless_angles_recovered(model):
    model = model()
    data = synthetic_task(model)
    truth = synthetic_trajectory(model)
    got = angles_from_markers(model, data)
    np.testing.assert_allclose(got.absolute(model), truth.phi, atol=1e-10, rtol=0)
    assert np.allclose(got.t, truth.t)
    if model.support.motion == "prescribed":
        np.testing.assert_allclose(got.support, truth.r_S, atol=1e-10, rtol=0)
    else:
        assert got.support is None
    assert max(float(r.max()) for r in got.residuals.values()) < 1e-12
    assert got.synthetic


def test_support_from_fit_equals_marker_when_noiseless():
    model = upper()
    data = synthetic_task(model)
    a = angles_from_markers(model, data, support_from="marker").support
    b = angles_from_markers(model, data, support_from="fit").support
    np.testing.assert_allclose(a, b, atol=1e-12)
    # with noise, the marker at the base joint gives r_S directly (the paper tracks S)
    noisy = synthetic_task(model, noise_std=1e-3, seed=3)
    np.testing.assert_array_equal(angles_from_markers(model, noisy).support, noisy.markers["S"])


def test_fit_rotation_handles_large_angles_and_unwraps():
    local = np.array([[0.0, 0.0], [0.3, 0.05], [0.1, -0.02]])
    phi = np.linspace(-3.0, 9.0, 50)  # more than a turn
    s, c = np.sin(phi)[:, None], np.cos(phi)[:, None]
    o = np.array([0.2, -0.1])
    pts = o + np.stack([local[:, 0] * s + local[:, 1] * c, -local[:, 0] * c + local[:, 1] * s], -1)
    got, origin = fit_rotation(local, pts)
    assert np.allclose(np.angle(np.exp(1j * (got - phi))), 0, atol=1e-12)
    assert np.allclose(origin, o, atol=1e-12)
    model = upper()
    data = synthetic_task(model)
    assert np.all(np.abs(np.diff(angles_from_markers(model, data).angles["S2"])) < 0.2)


def test_missing_marker_column_is_named():
    model = upper()
    data = synthetic_task(model)
    data = dataclasses.replace(
        data, markers={k: v for k, v in data.markers.items() if k != "W"}, source="trial.csv"
    )
    with pytest.raises(MotionError) as err:
        angles_from_markers(model, data)
    msg = str(err.value)
    assert "trial.csv" in msg and "W_x" in msg and "S2" in msg


def test_model_without_enough_markers():
    model = dataclasses.replace(upper(), markers=upper().markers[:2])  # S, E only
    E = np.tile([0.0, -0.311], (5, 1))
    data = MarkerData(np.linspace(0, 1, 5), {"S": np.zeros((5, 2)), "E": E}, source="x.csv")
    with pytest.raises(MotionError, match="segment 'S2' needs two markers"):
        angles_from_markers(model, data)


def test_wrong_units_detected_by_residual():
    model = upper()
    data = synthetic_task(model)
    mm = dataclasses.replace(data, markers={k: v * 1000 for k, v in data.markers.items()})
    with pytest.raises(MotionError, match="units"):
        angles_from_markers(model, mm)


def test_marker_data_validation():
    t = np.linspace(0, 1, 4)
    xy = np.zeros((4, 2))
    bad = xy.copy()
    bad[2, 1] = np.nan
    with pytest.raises(MotionError, match=r"column 'E_y'.*NaN"):
        MarkerData(t, {"E": bad}, source="f.trc")
    with pytest.raises(MotionError, match="increase"):
        MarkerData(np.array([0, 0.1, 0.1, 0.3]), {"E": xy})
    with pytest.raises(MotionError, match="shape"):
        MarkerData(t, {"E": np.zeros((3, 2))})


def _moving_knee_with_markers(*extra):
    """tests/data/moving_knee.toml (the knee centre moves with its angle by ~3 cm) with
    markers: on the thigh, on the shank, and at the knee — on the thigh at the knee's
    ``at`` and at the shank's origin, neither of which is a fixed point of the other
    segment."""
    from pathlib import Path

    from symbio.model import load_model
    from symbio.model.types import Marker

    model = load_model(Path(__file__).parents[1] / "data" / "moving_knee.toml")
    knee = next(j for j in model.joints if j.name == "knee")
    markers = [Marker("HIP", "ground", (0.0, 0.0)), Marker("THI", "thigh", (0.2, 0.03)),
               Marker("SH1", "shank", (0.1, 0.02)), Marker("SH2", "shank", (0.3, -0.01)),
               Marker("ANK", "shank", (0.43, 0.0)), Marker("TOE", "foot", (0.1, 0.05)),
               Marker("KNE", "thigh", tuple(knee.at)), Marker("KNS", "shank", (0.0, 0.0)),
               *extra]
    return dataclasses.replace(model, markers=tuple(markers))


def test_markers_at_a_moving_joint_centre_are_not_taken_as_fixed_points():
    """The knee marker on the thigh (at the knee's θ = 0 place) and the one at the shank's
    origin are not used across the knee: the angles stay exact."""
    model = _moving_knee_with_markers()
    assert [n for n, _ in segment_markers(model, "thigh")] == ["HIP", "THI", "KNE"]
    assert [n for n, _ in segment_markers(model, "shank")] == ["SH1", "SH2", "ANK", "KNS"]
    data = synthetic_task(model)
    truth = synthetic_trajectory(model)
    knee_travel = np.ptp(np.linalg.norm(data.markers["KNS"] - data.markers["KNE"], axis=1))
    assert knee_travel > 5e-3  # the centre does move: a fixed-point fit would be off
    got = angles_from_markers(model, data)
    np.testing.assert_allclose(got.absolute(model), truth.phi, atol=1e-10, rtol=0)


def test_a_segment_with_markers_only_at_a_moving_joint_says_so():
    model = _moving_knee_with_markers()
    only_knee = dataclasses.replace(
        model, markers=tuple(m for m in model.markers if m.name not in ("SH1", "SH2", "KNS")))
    data = synthetic_task(only_knee)
    with pytest.raises(MotionError, match="knee do not count: its centre moves"):
        angles_from_markers(only_knee, data)
