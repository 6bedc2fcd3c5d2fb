"""The static-optimization equations from the emitted CasADi functions
(``Formulation.symbolic_equations`` / ``symbolic_velocities``, what the NLPs are built from)
equal the numbers of ``Formulation.frame_equations`` / ``shortening_velocities`` from the
NumPy and the C kernels to 1e-13 relative, in every coordinate set, on random states with a
moving support and on the synthetic task (matrix-R's projection B̄ = RᵀB̂, rhs = Rᵀb
included, solved per frame by casadi.solve there and numpy.linalg.solve here)."""

from __future__ import annotations

import numpy as np
import pytest

from symbio.formulations import formulation, names
from symbio.kernels import casadi_functions, kernel_package
from symbio.model import load_model
from symbio.motion import Trajectory, load_motion
from tests.formulations._states import random_angles

casadi = pytest.importorskip("casadi")

MODEL = load_model("upper_limb")
SETS = tuple(names())
TOL = 1e-13


@pytest.fixture(scope="module")
def package():
    return kernel_package(MODEL, SETS)


def _random_trajectory(model, K: int, seed: int) -> Trajectory:
    rng = np.random.default_rng(seed)
    phi = np.array([random_angles(model, rng) for _ in range(K)])
    n = model.dof
    t = np.linspace(0.0, 1.0, K)
    support = [rng.normal(0, s, (K, 2)) for s in (0.05, 1.0, 3.0)]
    return Trajectory.from_angles(
        model, t, phi, rng.normal(0, 2, (K, n)), rng.normal(0, 5, (K, n)), *support
    )


def _symbolic_numbers(fm, functions, traj, params):
    """B, rhs, C (or None), v of every frame, evaluating the symbolic callables through
    one mapped casadi.Function."""
    args = fm.kernel_arguments(traj)
    sizes = [args[n].shape[1] for n in ("q", "qd", "qdd", "s")] + [len(params)]
    syms = [casadi.SX.sym(n, k) for n, k in zip(("q", "qd", "qdd", "s", "params"), sizes,
                                                strict=True)]
    B, rhs, C = fm.symbolic_equations(functions)(*syms)
    v = fm.symbolic_velocities(functions)(syms[0], syms[1], syms[3], syms[4])
    outs = [B, rhs, v] + ([] if C is None else [C])
    K = len(traj.t)
    res = casadi.Function("f", syms, outs).map(K)(
        args["q"].T, args["qd"].T, args["qdd"].T, args["s"].T, params
    )

    def frames(r, shape):
        return np.array(r).reshape(shape[0], K, shape[1]).transpose(1, 0, 2)

    got_C = None if C is None else frames(res[3], C.shape)
    return frames(res[0], B.shape), np.array(res[1]).T, got_C, np.array(res[2]).T


def _rel(a, b) -> float:
    """Largest difference per frame relative to the frame's largest entry."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape and np.isfinite(a).all() and np.isfinite(b).all()
    scale = np.abs(b).reshape(b.shape[0], -1).max(axis=1)
    return float((np.abs(a - b).reshape(b.shape[0], -1).max(axis=1) / scale).max())


@pytest.mark.parametrize("coords", SETS)
@pytest.mark.parametrize("motion", ["random", "synthetic"])
def test_symbolic_equations_equal_the_kernels_numbers(package, coords, motion):
    traj = (
        _random_trajectory(MODEL, 400, seed=12)
        if motion == "random"
        else load_motion(MODEL, "synthetic")
    )
    fm = formulation(coords, MODEL)
    functions = casadi_functions(package)
    assert functions is not None
    params = functions.default_parameters
    B, rhs, C, v = _symbolic_numbers(fm, functions, traj, params)
    worst = {}
    for backend in ("numpy", "c"):
        kern = package.load(backend)
        ref = fm.frame_equations(kern, traj)
        vref = fm.shortening_velocities(kern, traj)
        assert (C is None) == (ref.C is None)
        worst[f"{backend}:B"] = _rel(B, ref.B)
        worst[f"{backend}:rhs"] = _rel(rhs, ref.rhs)
        worst[f"{backend}:v"] = _rel(v, vref)
        if C is not None:
            worst[f"{backend}:C"] = _rel(C, ref.C)
    print(f"{coords} ({motion}): " + ", ".join(f"{k} {e:.1e}" for k, e in worst.items()))
    assert max(worst.values()) < TOL, worst


def test_symbolic_equations_take_modified_parameters(package):
    """A parameter changed at run time changes the symbolic equations as the kernels'."""
    traj = _random_trajectory(MODEL, 50, seed=13)
    functions = casadi_functions(package)
    rng = np.random.default_rng(3)
    params = functions.default_parameters * rng.uniform(0.9, 1.1, len(package.PARAMETERS))
    for coords in ("absolute_angles", "natural", "matrix_r"):
        fm = formulation(coords, MODEL)
        B, rhs, _C, v = _symbolic_numbers(fm, functions, traj, params)
        ref = fm.frame_equations(package.load("numpy"), traj, params=params)
        assert _rel(B, ref.B) < TOL and _rel(rhs, ref.rhs) < TOL
        vref = fm.shortening_velocities(package.load("numpy"), traj, params=params)
        assert _rel(v, vref) < TOL


def test_casadi_functions_are_lazy_and_shared(package):
    functions = casadi_functions(package)
    assert casadi_functions(package) is functions  # one per package
    assert set(functions) == set(package.FUNCTIONS)
    f = functions["natural_static_terms"]
    assert functions["natural_static_terms"] is f
    assert f.name_in() == ["q", "qd", "qdd", "s", "params"]
    np.testing.assert_array_equal(functions.default_parameters, package.DEFAULT_PARAMETERS)
