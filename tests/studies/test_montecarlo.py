"""Monte Carlo study: reproducibility across executors, band order, ranking, zero scale."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.model import load_model
from symbio.motion import load_motion
from symbio.solve import solve_motion
from symbio.studies.montecarlo import (
    Perturbation,
    montecarlo_study,
    parse_perturbation,
)
from symbio.studies.report import resolve_model_path

# m1_l0 (length offset) enters no static term: the forces cannot depend on it
PERTS = [
    Perturbation("m4_A", scale=0.1),
    Perturbation("segments.S2.mass", dist="uniform", scale=0.2),
    Perturbation("m3_E_c0", dist="lognormal", scale=0.05),
    Perturbation("m1_l0", scale=0.2),
]


@pytest.fixture(scope="module")
def model():
    return load_model(resolve_model_path("upper_limb"))


@pytest.fixture(scope="module")
def traj(model):
    return load_motion(model, "synthetic")


@pytest.fixture(scope="module")
def serial(model, traj):
    return montecarlo_study(model, traj, PERTS, n_samples=60, seed=7, workers=1)


def test_same_numbers_serial_and_processes(model, traj, serial):
    procs = montecarlo_study(model, traj, PERTS, n_samples=60, seed=7, workers=2)
    np.testing.assert_array_equal(serial.samples, procs.samples)
    np.testing.assert_array_equal(serial.bands, procs.bands)
    other = montecarlo_study(model, traj, PERTS, n_samples=60, seed=8, workers=1, batch=7)
    assert not np.array_equal(serial.samples, other.samples)


def test_same_numbers_with_dask(model, traj, serial):
    pytest.importorskip("dask.distributed", reason="Dask is an optional extra")
    dask = montecarlo_study(model, traj, PERTS, n_samples=60, seed=7, scheduler="local")
    np.testing.assert_array_equal(serial.bands, dask.bands)
    np.testing.assert_array_equal(serial.rho, dask.rho)


def test_bands_ordered_and_finite(serial):
    b = serial.bands
    assert b.shape == (5, 360, 8)
    assert np.all(np.isfinite(b))
    assert np.all(np.diff(b, axis=0) >= -1e-9)
    assert np.any(b[4] - b[0] > 1.0)  # the perturbations do move forces


def test_independent_parameter_ranks_last(serial):
    names = [n for n, _ in serial.ranking]
    assert names[-1] == "m1_l0"
    score = dict(serial.ranking)
    # m1_l0 enters no static term: only a chance correlation, times a force spread
    assert score["m1_l0"] < 0.2 * min(score["m4_A"], score["S2_m"])
    top = [n for n, _ in serial.ranking[:4]]
    assert "S2_m" in top and "m4_A" in top  # the load in hand and the main flexor


def test_zero_scale_reproduces_unperturbed(model, traj):
    res = montecarlo_study(
        model,
        traj,
        [Perturbation("m4_A", scale=0.0), Perturbation("S1_m", scale=0.0)],
        n_samples=3,
        workers=1,
    )
    ref = solve_motion(model, traj, cost="stress", p=2).force
    for b in range(5):
        np.testing.assert_array_equal(res.bands[b], ref)


def test_marker_noise_and_outputs(model, tmp_path):
    res = montecarlo_study(
        model,
        "synthetic",
        [Perturbation("marker_noise", scale=0.001), Perturbation("m4_A")],
        n_samples=4,
        workers=1,
    )
    assert [n for n, _ in res.ranking] == ["m4_A"]
    paths = res.write_csv(tmp_path) + res.draw(tmp_path)
    assert {p.name for p in paths} == {
        "montecarlo.csv",
        "montecarlo_summary.csv",
        "montecarlo_samples.csv",
        "montecarlo_bands.png",
        "montecarlo_ranking.png",
    }


def test_parse_and_errors(model, traj):
    assert parse_perturbation("m4_A=uniform:0.2") == Perturbation("m4_A", "uniform", 0.2)
    assert parse_perturbation("S1_l=normal:0.01:abs").relative is False
    assert parse_perturbation("marker_noise=0.002").scale == 0.002
    with pytest.raises(ValueError, match="unknown parameter"):
        montecarlo_study(model, traj, [Perturbation("nope")], n_samples=2, workers=1)
    with pytest.raises(ValueError, match="synthetic"):
        montecarlo_study(model, traj, [Perturbation("marker_noise")], n_samples=2, workers=1)
