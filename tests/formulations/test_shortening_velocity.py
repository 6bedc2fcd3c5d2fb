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


def _knee_moves_a_shank_point():
    """moving_knee with the tibialis anterior's origin (on the shank) moved by the knee,
    which its straight piece (shank to foot) does not span: the knee still changes its
    length."""
    import tempfile
    from pathlib import Path

    text = Path("tests/data/moving_knee.toml").read_text()
    old = 'origin = { body = "shank", at = ["0.13 m", "0.02 m"], z = "0.1 m" }'
    assert old in text
    text = text.replace(old, 'origin = { body = "shank", z = "0.1 m", moving = { joint = '
                        '"knee", xi = { theta = [-2.0, 0.0, 0.2], value = [0.10, 0.13, 0.14] }, '
                        'eta = { theta = [-2.0, 0.0, 0.2], value = [0.03, 0.02, 0.02] } } }')
    path = Path(tempfile.mkdtemp()) / "moving_point.toml"
    path.write_text(text)
    return load_model(path)


def _models():
    from symbio.model.library import planar_chain

    return {
        "upper_limb": lambda: load_model("upper_limb"),
        "chain3": lambda: planar_chain(3, muscles_per_segment=3, moving_support=True, seed=3),
        "moving_knee": lambda: load_model("tests/data/moving_knee.toml"),
        "branched": lambda: load_model("tests/data/branched.toml"),
        "moving_point": _knee_moves_a_shank_point,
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
            if hasattr(eq, "B_projected") and eq.B_projected is not None:
                # eq. (10): B̄ from the moment arms equals DᵀB (a joint that only moves a
                # path point included)
                kw = state(0.0)
                np.testing.assert_allclose(ev(eq.B, **kw), ev(eq.B_projected, **kw),
                                           rtol=1e-10, atol=1e-12)
        assert worst < 1e-8, (coords, worst)  # m/s; the differences are good to ~1e-11


def test_natural_joint_rates_are_the_angles_derivatives_off_the_constraints():
    """Measured points (markers) put |Q − P| off the segment's length: the natural set's
    joint rates are still the exact derivatives of its relative angles (the chain rule of
    atan2), at arbitrary x and ẋ."""
    model = load_model("tests/data/branched.toml")
    eq = derive(model, "natural")
    ev = Evaluator(eq)
    theta = sp.Matrix([eq.frames.relative_angle(j.name) for j in model.joints])
    chain = theta.jacobian(eq.q) * sp.Matrix(eq.qd)
    rng = np.random.default_rng(8)
    J = derive(model, "absolute_angles")
    x = Evaluator(J)(natural_points(model, J), q=random_angles(model, rng),
                     r=np.zeros(2)).ravel()
    for _ in range(5):
        kw = dict(q=x + rng.normal(0, 0.01, x.size), qd=rng.normal(0, 1, x.size),
                  r=np.zeros(2), rd=np.zeros(2))
        np.testing.assert_allclose(ev(eq.joint_rates(), **kw), ev(chain, **kw),
                                   rtol=1e-12, atol=1e-12)
