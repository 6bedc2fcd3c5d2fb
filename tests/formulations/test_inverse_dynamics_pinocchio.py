"""Inverse dynamics (no muscles) agrees with Pinocchio's RNEA, an independent library,
to 1e-9 on 100 random states: the upper limb and planar chains of 3 and 6 segments (with
point masses and loads), all with a moving support, in absolute and relative angles."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio", reason="Pinocchio (PyPI package 'pin') is a test extra")

from symbio.formulations import derive  # noqa: E402
from symbio.formulations.numeric import Evaluator  # noqa: E402
from symbio.model import load_model  # noqa: E402
from symbio.model.library import planar_chain  # noqa: E402
from tests.formulations import pinocchio_reference as ref  # noqa: E402
from tests.formulations._states import random_angles  # noqa: E402

MODELS = {
    "upper_limb": lambda: load_model("upper_limb"),
    "chain3": lambda: planar_chain(3, seed=1, extras=True),
    "chain6": lambda: planar_chain(6, seed=2, extras=True),
}


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("coords", ["joint", "relative"])
def test_inverse_dynamics_matches_pinocchio(name, coords):
    model = MODELS[name]()
    assert model.support.motion == "prescribed"
    eq = derive(model, coords)
    ev = Evaluator(eq)
    tau = eq.inverse_dynamics()
    A = ref.relative_from_absolute(model)  # θ = A φ
    rng = np.random.default_rng(2024)
    worst = 0.0
    for _ in range(100):
        phi = random_angles(model, rng)
        phid = rng.normal(0, 2, model.dof)
        phidd = rng.normal(0, 5, model.dof)
        r, rd, rdd = rng.normal(0, 0.1, 2), rng.normal(0, 1, 2), rng.normal(0, 3, 2)
        if coords == "joint":
            q, qd, qdd = phi, phid, phidd
            expect = ref.inverse_dynamics_absolute(
                model, phi, phid, phidd, support_acc=rdd, support_vel=rd, support_position=r
            )
        else:
            q, qd, qdd = A @ phi, A @ phid, A @ phidd
            expect = ref.inverse_dynamics_relative(
                model, q, qd, qdd, support_acc=rdd, support_vel=rd, support_position=r
            )
        got = ev(tau, q=q, qd=qd, qdd=qdd, r=r, rd=rd, rdd=rdd).ravel()
        err = np.abs(got - expect).max() / max(1.0, np.abs(expect).max())
        worst = max(worst, err)
    print(f"{name}/{coords}: worst relative difference to Pinocchio {worst:.2e}")
    assert worst < 1e-9
