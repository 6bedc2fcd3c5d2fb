"""Hill-type musculotendon units (issue 15): a muscle's physiological parameters and the
force it develops with a rigid tendon.

A muscle of a model file may carry a ``physiology`` table; without one it is an ideal force
generator (F = A σ), as before. With one, and when a solve asks for it (``--muscle-model
phys2``), its force at activation a is, with a rigid tendon and a constant fibre height
(seed 001, eqs. 12–14; OpenSim's ``DeGrooteFregly2016Muscle`` with
``ignore_tendon_compliance``)::

    F = (a · F₀ · f_L(l̃) · f_V(ṽ) + F₀ · f_PE(l̃)) · cos α,     a_min ≤ a ≤ 1

with l̃ = l^M / l^M_0 and ṽ = v^M / (v_max l^M_0) from the musculotendon length and
lengthening velocity (:func:`symbio.model.muscle_curves.rigid_tendon_fiber`). At a given
frame F is affine in a — F = gain · a + offset — which keeps static optimization a problem
in the activations of the same shape as the ideal one (:mod:`symbio.optimize.physiology`).

>>> unit = HillUnit(max_isometric_force=600.0, optimal_fiber_length=0.1,
...                 tendon_slack_length=0.2, pennation_angle=0.0)
>>> gain, offset = unit.force_terms(l_mt=0.3, v_mt=0.0)
>>> round(float(gain), 9), round(float(offset), 3)   # f_L(1) = 1; f_PE(1) = 0.0182
(600.0, 10.937)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symbio.model.errors import ModelError
from symbio.model.muscle_curves import CURVE_FAMILIES, DeGroote2016, rigid_tendon_fiber
from symbio.model.reader import Table

__all__ = ["HillUnit", "hill_force_terms", "parse_hill_unit"]


def hill_force_terms(l_mt, v_mt, f0, l_opt, l_slack, alpha0, v_max, curves, passive: bool,
                     lib: Any = np):
    """(gain, offset, l̃, ṽ) of F = gain · a + offset along the tendon (seed 001 eqs.
    13–14, rigid tendon): gain = F₀ f_L(l̃) f_V(ṽ) cos α, offset = F₀ f_PE(l̃) cos α (0
    without ``passive``), from the musculotendon length and lengthening velocity. One
    definition for numbers (``lib=numpy``) and for the kernels' SymPy expressions
    (``lib=sympy``, the constants symbols)."""
    l_m, v_m, cos_alpha = rigid_tendon_fiber(l_mt, v_mt, l_opt, l_slack, alpha0, lib)
    l_t, v_t = l_m / l_opt, v_m / (v_max * l_opt)
    gain = f0 * curves.active_force_length(l_t, lib) * curves.force_velocity(v_t, lib) * cos_alpha
    offset = f0 * curves.passive_force_length(l_t, lib) * cos_alpha if passive else 0 * l_t
    return gain, offset, l_t, v_t


@dataclass(frozen=True)
class HillUnit:
    """The physiological parameters of one musculotendon unit, in SI units:
    ``max_isometric_force`` F₀ [N], ``optimal_fiber_length`` l^M_0 [m],
    ``tendon_slack_length`` l^T_s [m], ``pennation_angle`` α₀ at the optimal fibre length
    [rad], ``max_contraction_velocity`` v_max [optimal fibre lengths per second],
    ``activation_time`` / ``deactivation_time`` τ_act / τ_deact [s] (seed 001 eq. 15),
    ``min_activation`` a_min, ``passive_force`` (False: the passive fibre force is left
    out, OpenSim's ``ignore_passive_fiber_force``) and the ``curves`` (De Groote et al.
    2016 by default, or Thelen 2003: :data:`symbio.model.muscle_curves.CURVE_FAMILIES`).
    The defaults of v_max, τ_act, τ_deact and a_min are those of OpenSim's
    ``DeGrooteFregly2016Muscle`` (10, 15 ms, 60 ms; its min_control 0)."""

    max_isometric_force: float
    optimal_fiber_length: float
    tendon_slack_length: float
    pennation_angle: float = 0.0
    max_contraction_velocity: float = 10.0
    activation_time: float = 0.015
    deactivation_time: float = 0.060
    min_activation: float = 0.0
    passive_force: bool = True
    curves: Any = field(default_factory=DeGroote2016)

    def fiber(self, l_mt, v_mt, lib: Any = np):
        """(l̃, ṽ, cos α): normalized fibre length and velocity (lengthening positive) and
        the pennation's cosine, from the musculotendon length ``l_mt`` [m] and lengthening
        velocity ``v_mt`` [m/s] (rigid tendon, constant fibre height)."""
        l_m, v_m, cos_alpha = rigid_tendon_fiber(
            l_mt, v_mt, self.optimal_fiber_length, self.tendon_slack_length,
            self.pennation_angle, lib)
        l0 = self.optimal_fiber_length
        return l_m / l0, v_m / (self.max_contraction_velocity * l0), cos_alpha

    def force_terms(self, l_mt, v_mt, lib: Any = np):
        """(gain, offset) of F = gain · a + offset [N] along the tendon: gain =
        F₀ f_L(l̃) f_V(ṽ) cos α, offset = F₀ f_PE(l̃) cos α (rigid tendon;
        :func:`hill_force_terms`)."""
        gain, offset, _, _ = hill_force_terms(
            l_mt, v_mt, self.max_isometric_force, self.optimal_fiber_length,
            self.tendon_slack_length, self.pennation_angle, self.max_contraction_velocity,
            self.curves, self.passive_force, lib)
        return gain, offset

    def to_document(self, default_force: float | None = None) -> dict[str, Any]:
        """The model-file table (SI numbers; F₀ omitted when it is ``default_force``)."""
        doc: dict[str, Any] = {}
        if default_force is None or self.max_isometric_force != default_force:
            doc["max_isometric_force"] = self.max_isometric_force
        doc |= {
            "optimal_fiber_length": self.optimal_fiber_length,
            "tendon_slack_length": self.tendon_slack_length,
            "pennation_angle": self.pennation_angle,
            "max_contraction_velocity": self.max_contraction_velocity,
            "activation_time": self.activation_time,
            "deactivation_time": self.deactivation_time,
            "min_activation": self.min_activation,
            "passive_force": self.passive_force,
            "curves": _family_name(self.curves),
        }
        return doc


def _family_name(curves: Any) -> str:
    for name, cls in CURVE_FAMILIES.items():
        if type(curves) is cls:
            return name
    raise ValueError(f"unknown curve family {curves!r}")


def _number(t: Table, name: str, default: float, lo: float, hi: float, what: str) -> float:
    """A plain number in [lo, hi] (or (lo, hi] when lo is excluded by ``what``)."""
    value = t.raw(name, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise t.error(name, f"expected a number ({what}), got {value!r}")
    x = float(value)
    if not (math.isfinite(x) and lo <= x <= hi):
        raise t.error(name, f"expected {what}, got {value!r}")
    return x


def parse_hill_unit(t: Table, default_force: float) -> HillUnit:
    """``[muscles.NAME.physiology]``: the unit's parameters, with units; F₀ defaults to
    ``default_force`` (the muscle's PCSA × σ_max)."""
    f0 = t.quantity("max_isometric_force", "force", default_force, positive=True)
    l_opt = t.quantity("optimal_fiber_length", "length", positive=True)
    l_slack = t.quantity("tendon_slack_length", "length", nonnegative=True)
    alpha = t.quantity("pennation_angle", "angle", 0.0, nonnegative=True)
    if not alpha < math.radians(80):
        raise t.error("pennation_angle", f"expected an angle in [0, 80) deg, got "
                                         f"{math.degrees(alpha):g} deg")
    v_max = _number(t, "max_contraction_velocity", 10.0, 1e-3, 1e3,
                    "a maximum contraction velocity in optimal fibre lengths per second, "
                    "between 0.001 and 1000")
    tau_act = t.quantity("activation_time", "time", 0.015, positive=True)
    tau_deact = t.quantity("deactivation_time", "time", 0.060, positive=True)
    a_min = _number(t, "min_activation", 0.0, 0.0, 0.99, "an activation in [0, 0.99]")
    passive = t.raw("passive_force", True)
    if not isinstance(passive, bool):
        raise t.error("passive_force", f"expected true or false, got {passive!r}")
    family = t.string("curves", "DeGroote2016", choices=tuple(CURVE_FAMILIES))
    t.finish()
    if not l_opt < 10 or not l_slack < 10:
        raise ModelError("fibre and tendon lengths of more than 10 m are not a muscle's",
                         key=t.path)
    return HillUnit(
        max_isometric_force=f0, optimal_fiber_length=l_opt, tendon_slack_length=l_slack,
        pennation_angle=alpha, max_contraction_velocity=v_max, activation_time=tau_act,
        deactivation_time=tau_deact, min_activation=a_min, passive_force=passive,
        curves=CURVE_FAMILIES[family](),
    )
