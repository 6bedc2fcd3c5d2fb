"""v = −dl/dt (seed 004 eq. 24) in every coordinate set, against central differences of
the set's own muscle lengths along a consistent motion: φ(t), r_S(t) quadratic in t, each
set's coordinates from the absolute-angle frames (tests/formulations/_states.py, written
independently of the sets). The support moves (a prescribed support carries muscle
origins), so a velocity that leaves out the support's motion fails here."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbio.formulations import derive, names
from symbio.formulations.numeric import Evaluator
from symbio.model import load_model
from tests.formulations._states import (
    _chain_derivatives,
    absolute_coordinates,
    natural_points,
    random_angles,
)


def _models():
    from symbio.model.library import planar_chain

    return {
        "upper_limb": lambda: load_model("upper_limb"),
        "chain3": lambda: planar_chain(3, muscles_per_segment=3, moving_support=True, seed=3),
        "moving_knee": lambda: load_model("tests/data/moving_knee.toml"),
    }


MODELS = _models()


def _coordinates(model, J, coords: str):
    """q(φ, r_S) of set ``coords`` and q̇, as expressions of the absolute-angle set's."""
    if coords in ("joint_angles",):
        T = sp.zeros(model.dof, model.dof)
        seg = [s.name for s in model.segments]
        for i, s in enumerate(model.segments):
            T[i, i] = 1
            p = model.parent_joint(s.name).parent
            if p in seg:
                T[i, seg.index(p)] = -1
        x = T * sp.Matrix(J.q)
    elif coords == "absolute_angles":
        x = sp.Matrix(J.q)
    elif coords == "absolute":
        x = absolute_coordinates(model, J)
    else:  # natural, matrix_r: the basic points
        x = natural_points(model, J)
    x, xd, _ = _chain_derivatives(J, x)
    return x, xd


@pytest.mark.parametrize("name", list(MODELS))
def test_velocity_is_minus_length_rate(name):
    model = MODELS[name]()
    J = derive(model, "absolute_angles")
    Jev = Evaluator(J)
    rng = np.random.default_rng(5)
    prescribed = bool(J.support.inputs)
    states = []
    for _ in range(4):
        phi0 = random_angles(model, rng)
        st = {"phi": phi0, "phid": rng.normal(0, 1.0, model.dof),
              "phidd": rng.normal(0, 2, model.dof)}
        if prescribed:
            st.update(r=rng.normal(0, 0.1, 2), rd=rng.normal(0, 1, 2), rdd=rng.normal(0, 3, 2))
        states.append(st)
    h = 1e-4

    def at(st, t):
        phi = st["phi"] + st["phid"] * t + 0.5 * st["phidd"] * t * t
        phid = st["phid"] + st["phidd"] * t
        kw = {"q": phi, "qd": phid}
        if prescribed:
            kw.update(r=st["r"] + st["rd"] * t + 0.5 * st["rdd"] * t * t,
                      rd=st["rd"] + st["rdd"] * t)
        return kw

    for coords in names():
        eq = derive(model, coords)
        ev = Evaluator(eq)
        x, xd = _coordinates(model, J, coords)
        lengths, v = eq.muscle_lengths(), eq.muscle_velocities()
        worst = 0.0
        for st in states:
            def state(t, st=st, x=x, xd=xd):
                kw = at(st, t)
                sup = {k: kw[k] for k in ("r", "rd") if k in kw}
                return dict(q=Jev(x, **kw).ravel(), qd=Jev(xd, **kw).ravel(), **sup)

            length = [ev(lengths, **state(k * h)).ravel() for k in (-2, -1, 1, 2)]
            fd = -(8 * (length[2] - length[1]) - (length[3] - length[0])) / (12 * h)
            got = ev(v, **state(0.0)).ravel()
            assert np.isfinite(got).all()
            worst = max(worst, float(np.abs(got - fd).max()))
        assert worst < 1e-8, (coords, worst)  # m/s; the differences are good to ~1e-11
