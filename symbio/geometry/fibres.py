"""The fibres of a model's Hill-type units over the joints' ranges (issue 15): a rigid
tendon leaves the fibre l^MT − l^T_s along the tendon, so a tendon slack length at or above
the musculotendon length anywhere in the range is a model error, named with the posture.

>>> from symbio.model import load_model
>>> r = fibre_ranges(load_model("upper_limb_hill"))["m3"]
>>> 0.5 < r.l_tilde_min < 1.0 < r.l_tilde_max < 1.5
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from symbio.geometry.posture import path_geometry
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


def _postures(model: Model, joints: list[str]) -> dict[str, np.ndarray | float]:
    """The grid over ``joints``' ranges as one posture of arrays (the numeric geometry
    takes arrays), the other joints at the reference posture."""
    per = max(2, int(SAMPLES ** (1 / max(1, len(joints)))))
    grids = np.meshgrid(*[np.linspace(*model.joint(j).range, per) for j in joints],
                        indexing="ij")
    return {**model.reference_posture,
            **{j: g.ravel() for j, g in zip(joints, grids, strict=True)}}


def fibre_ranges(model: Model) -> dict[str, FibreRange]:
    """Every Hill unit's :class:`FibreRange` (a muscle without one is left out)."""
    out = {}
    for mu in model.muscles:
        unit = mu.physiology
        if unit is None:
            continue
        joints = model.crossed_joints(mu)
        theta = _postures(model, joints)
        l_mt = np.broadcast_to(path_geometry(model, theta, mu).length,
                               np.shape(theta[joints[0]]))
        k = int(np.argmin(l_mt))
        lts = unit.fiber(l_mt[l_mt > unit.tendon_slack_length], 0.0)[0]
        shortest = {**model.reference_posture, **{j: float(theta[j][k]) for j in joints}}
        out[mu.name] = FibreRange(
            float(np.min(lts)) if lts.size else math.nan,
            float(np.max(lts)) if lts.size else math.nan,
            shortest, float(l_mt[k] - unit.tendon_slack_length))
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
