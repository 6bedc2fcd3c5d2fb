"""The fibres of a model's Hill-type units over the joints' ranges (issue 15): a rigid
tendon leaves the fibre l^MT − l^T_s along the tendon, so a tendon slack length at or above
the musculotendon length anywhere in the range is a model error, named with the posture.

>>> from symbio.model import load_model
>>> r = fibre_ranges(load_model("upper_limb_hill"))["m3"]
>>> 0.5 < r.l_tilde_min < 1.0 < r.l_tilde_max < 1.5
True
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from symbio.geometry.posture import path_length
from symbio.model import Model, ModelError

__all__ = ["FibreRange", "check_fibres", "fibre_ranges"]

#: postures sampled per muscle (a grid over the joints it crosses, the others at the
#: reference posture)
SAMPLES = 1_000


@dataclass(frozen=True)
class FibreRange:
    """A unit's normalized fibre length l̃ = l^M / l^M_0 over the crossed joints' ranges,
    and the posture of its shortest musculotendon length (``shortest``, θ by joint) with the
    slack l^MT − l^T_s there [m]."""

    l_tilde_min: float
    l_tilde_max: float
    shortest: dict[str, float]
    slack: float


def _postures(model: Model, joints: list[str]):
    per = max(2, int(SAMPLES ** (1 / max(1, len(joints)))))
    grids = [np.linspace(*model.joint(j).range, per) for j in joints]
    base = dict(model.reference_posture)
    for values in itertools.product(*grids):
        yield {**base, **dict(zip(joints, map(float, values), strict=True))}


def fibre_ranges(model: Model) -> dict[str, FibreRange]:
    """Every Hill unit's :class:`FibreRange` (a muscle without one is left out)."""
    out = {}
    for mu in model.muscles:
        unit = mu.physiology
        if unit is None:
            continue
        best, lts = None, []
        for theta in _postures(model, model.crossed_joints(mu)):
            l_mt = path_length(model, theta, mu)
            if best is None or l_mt < best[0]:
                best = (l_mt, theta)
            along = l_mt - unit.tendon_slack_length
            if along > 0:
                lts.append(float(unit.fiber(l_mt, 0.0)[0]))
        slack = best[0] - unit.tendon_slack_length
        out[mu.name] = FibreRange(min(lts, default=math.nan), max(lts, default=math.nan),
                                  best[1], slack)
    return out


def check_fibres(model: Model) -> dict[str, FibreRange]:
    """:func:`fibre_ranges`, raising a :class:`~symbio.model.ModelError` naming the muscle,
    the key and the posture where a musculotendon length is not longer than its tendon
    slack length."""
    ranges = fibre_ranges(model)
    for name, r in ranges.items():
        if not r.slack > 0:
            unit = model.muscle(name).physiology
            l_mt = r.slack + unit.tendon_slack_length
            where = ", ".join(f"{j} = {math.degrees(r.shortest[j]):.4g} deg"
                              for j in model.crossed_joints(name))
            raise ModelError(
                f"muscle {name}: its tendon slack length {unit.tendon_slack_length:.6g} m is "
                f"not shorter than its musculotendon length {l_mt:.6g} m at {where}: a rigid "
                "tendon would leave the fibres no length (shorten the tendon, or set the "
                "path's l0)",
                key=f"muscles.{name}.physiology.tendon_slack_length", file=model.source)
    return ranges
