"""The emitted ``muscle_units`` kernel (issue 15): each Hill unit's F = gain · a + offset
from the musculotendon kinematics, in every coordinate set and printer, against the same
formula evaluated in NumPy on the kernels' own lengths and velocities, and its exact
derivative against finite differences."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.formulations import derive, formulation
from symbio.kernels import kernel_package
from symbio.model import load_model
from symbio.motion import load_motion


@pytest.fixture(scope="module")
def hill():
    return load_model("upper_limb_hill")


@pytest.mark.parametrize("coords", ["absolute_angles", "natural"])
@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_kernel_equals_the_units_on_the_kernels_kinematics(hill, coords, backend):
    kernels = kernel_package(hill, (coords,)).load(backend)
    fm = formulation(coords, hill)
    traj = load_motion(hill, "synthetic")
    q, qd, _ = fm.coordinates(traj)
    s = traj.support_inputs()
    gain, offset, l_tilde, v_tilde = (x[:, :, 0] for x in fm.kernel(kernels, "muscle_units")(
        q, qd, s))
    l_mt = fm.kernel(kernels, "muscle_lengths")(q, s)[:, :, 0]
    v_mt = -fm.shortening_velocities(kernels, traj)
    for j, mu in enumerate(hill.muscles):
        if mu.physiology is None:
            assert np.all(gain[:, j] == mu.force_max) and np.all(offset[:, j] == 0)
            continue
        g, p = mu.physiology.force_terms(l_mt[:, j], v_mt[:, j])
        lt, vt, _ = mu.physiology.fiber(l_mt[:, j], v_mt[:, j])
        f0 = mu.physiology.max_isometric_force
        np.testing.assert_allclose(gain[:, j], g, rtol=0, atol=1e-12 * f0)
        np.testing.assert_allclose(offset[:, j], p, rtol=0, atol=1e-12 * f0)
        np.testing.assert_allclose(l_tilde[:, j], lt, rtol=1e-12)
        np.testing.assert_allclose(v_tilde[:, j], vt, rtol=0, atol=1e-12)
    # the units see a range of fibre lengths and velocities (the test is not at one point)
    hill_cols = [j for j, mu in enumerate(hill.muscles) if mu.physiology is not None]
    assert np.ptp(l_tilde[:, hill_cols]) > 0.2 and np.max(np.abs(v_tilde[:, hill_cols])) > 0.05


def test_exact_derivative_of_the_gain(hill):
    """∂gain/∂q of the SymPy expression equals central finite differences of the same
    expression (exact derivatives are available to any consumer of the kernels)."""
    eq = derive(hill, "absolute_angles")
    gain, _, _, _ = eq.muscle_units()
    values = {p.symbol: p.value for p in eq.symbols.parameters}
    g = gain[0].subs(values)  # m1: crosses the elbow
    subs = {eq.q[0]: 0.4, eq.q[1]: 1.6, eq.qd[0]: 0.3, eq.qd[1]: -0.8}
    exact = float(sp.diff(g, eq.q[1]).subs(subs))
    h = 1e-6
    up = float(g.subs({**subs, eq.q[1]: 1.6 + h}))
    down = float(g.subs({**subs, eq.q[1]: 1.6 - h}))
    assert exact == pytest.approx((up - down) / (2 * h), rel=1e-6)
    assert abs(exact) > 1.0  # N/rad: the gain does change with the angle


def test_thelen_pieces_are_emitted_in_every_target(hill):
    """Thelen's piecewise curves become conditionals in C, NumPy and CasADi, equal to the
    NumPy evaluation (the motion crosses from shortening to lengthening)."""
    from symbio.kernels import casadi_functions
    from symbio.model import set_parameter

    model = set_parameter(hill, "muscles.m1.physiology.curves", "Thelen2003")
    model = set_parameter(model, "muscles.m5.physiology.curves", "Thelen2003")
    fm = formulation("absolute_angles", model)
    traj = load_motion(model, "synthetic")
    q, qd, _ = fm.coordinates(traj)
    s = traj.support_inputs()
    package = kernel_package(model, ("absolute_angles",))
    functions = casadi_functions(package)
    for backend in ("c", "numpy"):
        kernels = package.load(backend)
        gain, offset, _, v_tilde = (x[:, :, 0] for x in fm.kernel(kernels, "muscle_units")(
            q, qd, s))
        l_mt = fm.kernel(kernels, "muscle_lengths")(q, s)[:, :, 0]
        v_mt = -fm.shortening_velocities(kernels, traj)
        for j in (0, 4):
            unit = model.muscles[j].physiology
            g, p = unit.force_terms(l_mt[:, j], v_mt[:, j])
            np.testing.assert_allclose(gain[:, j], g, rtol=0, atol=1e-12 * 1e3)
            np.testing.assert_allclose(offset[:, j], p, rtol=0, atol=1e-12 * 1e3)
            assert v_tilde[:, j].min() < 0 < v_tilde[:, j].max()
        for k in (0, 100, 250):
            out = functions["absolute_angles_muscle_units"](
                q[k], qd[k], s[k], functions.default_parameters)
            np.testing.assert_allclose(np.array(out[0]).ravel(), gain[k], rtol=0, atol=1e-9)
