"""Hill-type muscle curves of De Groote et al. (2016), as OpenSim's
``DeGrooteFregly2016Muscle`` implements them, and of Thelen (2003), as its
``Thelen2003Muscle`` does (issue 15); :mod:`symbio.model.hill` builds a musculotendon unit's
force from them.

Every curve takes normalized quantities — fibre length l̃ = l^M / l^M_0, fibre velocity
ṽ = v^M / v^M_max (shortening negative), tendon length l̃_T = l^T / l^T_s — and a math
library, ``numpy`` (default) or ``sympy``, so that one definition gives numbers and the
closed-form expressions that the kernels would emit with exact derivatives (one algorithm
for every scalar type). The constants are the published ones with OpenSim's adjustments,
which make f_L(1) = 1 and f_V(0) = 1 exactly; they are checked against OpenSim itself in
tests/opensim/test_import.py.

>>> c = DeGroote2016()
>>> [round(float(v), 12) for v in (c.active_force_length(1.0), c.force_velocity(0.0),
...                                c.passive_force_length(1.6), c.tendon_force_length(1.0))]
[1.0, 1.0, 1.0, 0.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import ModuleType

import numpy as np

__all__ = ["CURVE_FAMILIES", "DeGroote2016", "Thelen2003", "rigid_tendon_fiber"]

# active force-length: three Gaussian-like terms b1 exp(−½ (l̃ − b2)² / (b3 + b4 l̃)²)
_B = (
    (0.8150671134243542, 1.055033428970575, 0.162384573599574, 0.063303448465465),
    (0.433004984392647, 0.716775413397760, -0.029947116970696, 0.200356847296188),
    (0.1, 1.0, 0.353553390593274, 0.0),
)
# force-velocity: d1 log((d2 ṽ + d3) + sqrt((d2 ṽ + d3)² + 1)) + d4
_D1, _D2, _D3, _D4 = -0.3211346127989808, -8.149, -0.374, 0.8825327733249912
# passive: exponential with kPE = 4, offset so that f_PE(l̃_min) = 0
_KPE = 4.0
# tendon: c1 exp(kT (l̃_T − c2)) − c3
_C1, _C2, _C3 = 0.2, 1.0, 0.2


@dataclass(frozen=True)
class DeGroote2016:
    """The curves of De Groote et al. (2016) with their two shape parameters:
    ``passive_strain`` e₀, the fibre strain at which the passive force is F₀ (0.6), and
    ``tendon_strain``, the tendon strain at which the tendon force is F₀ (0.049);
    ``min_fiber_length``: the normalized fibre length where the passive force is zero
    (OpenSim's 0.2)."""

    passive_strain: float = 0.6
    tendon_strain: float = 0.049
    min_fiber_length: float = 0.2

    def __post_init__(self) -> None:
        for name in ("passive_strain", "tendon_strain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if not (0 <= self.min_fiber_length < 1):
            raise ValueError(f"min_fiber_length must lie in [0, 1), got "
                             f"{self.min_fiber_length!r}")

    def active_force_length(self, l_tilde, lib: ModuleType = np):
        """f_L(l̃): the active force-length multiplier (1 at l̃ = 1)."""
        return sum(b1 * lib.exp(-0.5 * (l_tilde - b2) ** 2 / (b3 + b4 * l_tilde) ** 2)
                   for b1, b2, b3, b4 in _B)

    def passive_force_length(self, l_tilde, lib: ModuleType = np):
        """f_PE(l̃): the passive force multiplier (0 at ``min_fiber_length``, 1 at
        1 + ``passive_strain``)."""
        e0 = self.passive_strain
        offset = math.exp(_KPE * (self.min_fiber_length - 1.0) / e0)
        return (lib.exp(_KPE * (l_tilde - 1.0) / e0) - offset) / (math.exp(_KPE) - offset)

    def force_velocity(self, v_tilde, lib: ModuleType = np):
        """f_V(ṽ): the force-velocity multiplier (1 at ṽ = 0, shortening ṽ < 0)."""
        x = _D2 * v_tilde + _D3
        return _D1 * lib.log(x + lib.sqrt(x**2 + 1)) + _D4

    def force_velocity_inverse(self, f_v, lib: ModuleType = np):
        """ṽ of a force-velocity multiplier: the inverse of :meth:`force_velocity`."""
        return (lib.sinh((f_v - _D4) / _D1) - _D3) / _D2

    def tendon_force_length(self, lt_tilde, lib: ModuleType = np):
        """f_T(l̃_T): the tendon force multiplier (0 at slack length, 1 at strain
        ``tendon_strain``)."""
        k_t = math.log((1.0 + _C3) / _C1) / self.tendon_strain
        return _C1 * lib.exp(k_t * (lt_tilde - _C2)) - _C3


def _where(lib: ModuleType, pieces):
    """``pieces`` = [(value, condition), …, (value, True)] as NumPy's elementwise choice
    or a SymPy Piecewise (emitted as conditionals in C, NumPy and CasADi)."""
    if lib is np:
        out = pieces[-1][0]
        for value, cond in reversed(pieces[:-1]):
            out = np.where(cond, value, out)
        return out
    return lib.Piecewise(*pieces)


@dataclass(frozen=True)
class Thelen2003:
    """The curves of Thelen (2003) as OpenSim 4.6's ``Thelen2003Muscle`` computes them,
    at full activation (the force per unit activation static optimization uses): active
    force-length exp(−(l̃ − 1)²/γ), passive (exp(k_PE (l̃ − 1)/ε₀) − 1)/(exp(k_PE) − 1) for
    l̃ > 1 (else 0), and the force-velocity relation inverted in closed form — shortening
    (1 + ṽ)/(1 − ṽ/A_f) (0 below ṽ = −1), lengthening (F_len − 1 + ṽ c F_len)/(F_len − 1 + ṽ c)
    with c = 2 + 2/A_f up to ``fv_threshold`` · F_len, linear beyond. Parameters are
    OpenSim's defaults (``KshapeActive``, ``KshapePassive``, ``FmaxMuscleStrain``, ``Af``,
    ``Flen``, ``fv_linear_extrap_threshold``). Thelen scales v_max by 0.25 + 0.75 a, which
    would make the force non-affine in a; at a = 1, as here and in OpenSim's static
    optimization, the factor is 1.

    >>> c = Thelen2003()
    >>> [round(float(v), 12) for v in (c.active_force_length(1.0), c.force_velocity(0.0),
    ...                                c.passive_force_length(1.6), c.force_velocity(-1.5))]
    [1.0, 1.0, 1.0, 0.0]
    """

    k_shape_active: float = 0.45
    k_shape_passive: float = 5.0
    fmax_muscle_strain: float = 0.6
    af: float = 0.25
    flen: float = 1.4
    fv_threshold: float = 0.95

    def active_force_length(self, l_tilde, lib: ModuleType = np):
        """f_L(l̃) = exp(−(l̃ − 1)² / γ)."""
        return lib.exp(-((l_tilde - 1.0) ** 2) / self.k_shape_active)

    def passive_force_length(self, l_tilde, lib: ModuleType = np):
        """f_PE(l̃): 0 up to the optimal length, exponential beyond (1 at 1 + ε₀)."""
        k, e0 = self.k_shape_passive, self.fmax_muscle_strain
        rising = (lib.exp(k * (l_tilde - 1.0) / e0) - 1.0) / (math.exp(k) - 1.0)
        return _where(lib, [(rising, l_tilde > 1.0), (0.0 * l_tilde + 0.0, True)])

    def force_velocity(self, v_tilde, lib: ModuleType = np):
        """f_V(ṽ) at full activation (ṽ = v^M / (v_max l^M_0), lengthening positive)."""
        af, flen = self.af, self.flen
        c = 2.0 + 2.0 / af
        f0 = self.fv_threshold * flen
        v0 = (f0 - 1.0) * (flen - 1.0) / (c * (flen - f0))
        slope = (flen - 1.0) ** 2 / (c * (flen - f0) ** 2)
        with np.errstate(divide="ignore", invalid="ignore"):  # NumPy evaluates every piece
            shortening = (1.0 + v_tilde) / (1.0 - v_tilde / af)
            lengthening = (flen - 1.0 + v_tilde * c * flen) / (flen - 1.0 + v_tilde * c)
            beyond = f0 + (v_tilde - v0) / slope
            return _where(lib, [(0.0 * v_tilde + 0.0, v_tilde <= -1.0),
                                (shortening, v_tilde <= 0.0),
                                (lengthening, v_tilde < v0), (beyond, True)])


#: the curve families a model file may name (``curves = "..."`` of a muscle's physiology)
CURVE_FAMILIES: dict[str, type] = {"DeGroote2016": DeGroote2016, "Thelen2003": Thelen2003}


def rigid_tendon_fiber(l_mt, v_mt, l_opt, l_slack, alpha_opt, lib: ModuleType = np):
    """The fibre of a musculotendon unit with a rigid tendon and constant fibre height
    (the pennation model of OpenSim's muscles): from the musculotendon length ``l_mt`` and
    lengthening velocity ``v_mt`` [m, m/s], the fibre length l^M = √((l^MT − l^T_s)² + h²)
    with h = l^M_0 sin α₀, cos α = (l^MT − l^T_s) / l^M and the fibre velocity
    v^M = v^MT cos α. Returns (l^M, v^M, cos α); l̃ = l^M / l^M_0. The constants may be
    numbers (checked) or SymPy symbols (``lib=sympy``: the kernels' expressions).

    >>> [round(float(v), 12) for v in rigid_tendon_fiber(0.3, 0.1, 0.1, 0.2, 0.0)]
    [0.1, 0.1, 1.0]
    """
    numbers = all(isinstance(c, int | float) for c in (l_opt, l_slack, alpha_opt))
    if numbers and not (l_opt > 0 and l_slack >= 0 and 0 <= alpha_opt < math.pi / 2):
        raise ValueError("need l_opt > 0, l_slack >= 0 and 0 <= alpha_opt < pi/2")
    height = l_opt * (math.sin(alpha_opt) if numbers else lib.sin(alpha_opt))
    along = l_mt - l_slack
    l_m = lib.sqrt(along**2 + height**2)
    cos_alpha = along / l_m
    return l_m, v_mt * cos_alpha, cos_alpha
