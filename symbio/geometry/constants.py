"""Every constant of a model, made once by a *leaf* function: SymPy symbols during a
derivation (then runtime parameters of the kernels, ../shared/DESIGN.md "Kernels"), plain
numbers for numeric geometry. The names, model-document keys, units and order of the
constants are defined here only; a muscle path's own constants come from its path class.

>>> from symbio.model import load_model
>>> c = ModelConstants.numeric(load_model("upper_limb"))
>>> c.segments["S1"].m, c.g
(3.2, 9.81)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from symbio.geometry.algebra import NUMERIC
from symbio.geometry.frames import frames_from_angles
from symbio.model import Model, ModelError
from symbio.model.names import identifier
from symbio.model.paths import Leaf

__all__ = [
    "ModelConstants",
    "MuscleConstants",
    "SegmentConstants",
    "numeric_leaf",
    "parameter_keys",
]


def numeric_leaf(name: str, key: str, value: float, unit: str, description: str = "") -> float:
    """The leaf of numeric geometry: the value itself."""
    return float(value)


def _recording(leaf: Leaf, keys: dict[str, str], source: str | None) -> Leaf:
    """``leaf``, recording each constant's name → key in ``keys``; two constants of one
    name (two model names that join into one identifier: muscle ``a`` crossing joint
    ``b_c`` and muscle ``a_b`` crossing joint ``c`` both make ``a_b_c_c0``) are a
    :class:`~symbio.model.ModelError` naming both keys."""

    def record(name: str, key: str, value: float, unit: str, description: str = "") -> Any:
        if name in keys:
            raise ModelError(
                f"'{key}' and '{keys[name]}' both make the kernel parameter '{name}': "
                "rename one of the names they are made of",
                key=key,
                file=source,
            )
        keys[name] = key
        return leaf(name, key, value, unit, description)

    return record


def parameter_keys(model: Model) -> dict[str, str]:
    """The names of the model's kernel parameters (in order) and the document key of
    each; raises :class:`~symbio.model.ModelError` when two constants share a name.

    >>> from symbio.model import load_model
    >>> list(parameter_keys(load_model("upper_limb")).items())[:2]
    [('g', 'model.gravity'), ('S1_m', 'segments.S1.mass')]
    """
    return dict(ModelConstants.numeric(model).keys)


@dataclass
class SegmentConstants:
    """m, l, ξ_C, η_C, J_C of one segment (seed 004, Table 2)."""

    m: Any
    l: Any
    xi_C: Any
    eta_C: Any
    J_C: Any


@dataclass
class HillConstants:
    """The constants of a muscle's Hill unit (:class:`symbio.model.hill.HillUnit`) that its
    force terms depend on: F₀, l^M_0, l^T_s, α₀, v_max."""

    f0: Any
    l_opt: Any
    l_slack: Any
    alpha0: Any
    v_max: Any


@dataclass
class MuscleConstants:
    """PCSA ``A``, stress bounds and the path's own constants of one muscle, and its Hill
    unit's (None for an ideal force generator)."""

    A: Any
    sigma_min: Any
    sigma_max: Any
    path: Any
    hill: HillConstants | None = None


def _hill_constants(mus, n: str, k: str, leaf: Leaf) -> HillConstants | None:
    """A muscle's Hill-unit constants (after its path's in the parameter order)."""
    u = mus.physiology
    if u is None:
        return None
    k = f"{k}.physiology"
    return HillConstants(
        f0=leaf(f"{n}_F0", f"{k}.max_isometric_force", u.max_isometric_force, "N", "F0"),
        l_opt=leaf(f"{n}_lopt", f"{k}.optimal_fiber_length", u.optimal_fiber_length, "m",
                   "optimal fibre length"),
        l_slack=leaf(f"{n}_lts", f"{k}.tendon_slack_length", u.tendon_slack_length, "m",
                     "tendon slack length"),
        alpha0=leaf(f"{n}_alpha0", f"{k}.pennation_angle", u.pennation_angle, "rad",
                    "pennation angle at the optimal fibre length"),
        v_max=leaf(f"{n}_vmax", f"{k}.max_contraction_velocity", u.max_contraction_velocity,
                   "1/s", "maximum contraction velocity [optimal fibre lengths per s]"),
    )


class ModelConstants:
    """The constants of ``model``, each made by ``leaf(name, key, value, unit,
    description)``, in a fixed order (the order of the kernels' parameter vector):
    gravity; per segment m, l, ξ_C, η_C, J_C; joint locations that are not structural (a
    joint off its parent's distal end, or off the support's origin); a fixed support's
    position; per muscle A, σ_min, σ_max, its path's constants and its Hill unit's (F₀,
    l^M_0, l^T_s, α₀, v_max); point masses; loads.
    """

    def __init__(self, model: Model, leaf: Leaf) -> None:
        self.model = model
        #: parameter name → document key, in order (names are unique: see _recording)
        self.keys: dict[str, str] = {}
        leaf = _recording(leaf, self.keys, model.source)
        self.g = leaf("g", "model.gravity", model.gravity, "m/s^2", "gravity (along -Y)")
        self.segments: dict[str, SegmentConstants] = {}
        for s in model.segments:
            n, k = identifier(s.name), f"segments.{s.name}"
            self.segments[s.name] = SegmentConstants(
                m=leaf(f"{n}_m", f"{k}.mass", s.mass, "kg", f"mass of {s.name}"),
                l=leaf(f"{n}_l", f"{k}.length", s.length, "m", f"length of {s.name}"),
                xi_C=leaf(f"{n}_xiC", f"{k}.com[0]", s.com[0], "m", f"xi of CoM of {s.name}"),
                eta_C=leaf(f"{n}_etaC", f"{k}.com[1]", s.com[1], "m", f"eta of CoM of {s.name}"),
                J_C=leaf(
                    f"{n}_JC", f"{k}.inertia", s.inertia, "kg*m^2", f"inertia of {s.name} at CoM"
                ),
            )
        # joint locations on their parent: structural (distal end, support origin) or leaves
        self.joint_at: dict[str, tuple[Any, Any]] = {}
        self.joint_at_distal: dict[str, bool] = {}
        for j in model.joints:
            if j.parent == model.support.name:
                distal = j.at == (0.0, 0.0)
                base: tuple[Any, Any] = (0, 0)
            else:
                distal = j.at == (model.segment(j.parent).length, 0.0)
                base = (self.segments[j.parent].l, 0)
            if j.location is not None:  # moving: its functions, numbers in the kernels
                self.joint_at_distal[j.name] = False
                self.joint_at[j.name] = j.location
                continue
            self.joint_at_distal[j.name] = distal
            if distal:
                self.joint_at[j.name] = base
            else:
                n, k = f"{identifier(j.name)}_at", f"joints.{j.name}.at"
                self.joint_at[j.name] = (
                    leaf(f"{n}_xi", f"{k}[0]", j.at[0], "m", f"joint {j.name} on {j.parent}"),
                    leaf(f"{n}_eta", f"{k}[1]", j.at[1], "m", f"joint {j.name} on {j.parent}"),
                )
        sup = model.support
        if sup.motion == "fixed":
            self.support_position: tuple[Any, Any] | None = (
                leaf("S0_x", "support.position[0]", sup.position[0], "m", "support x"),
                leaf("S0_y", "support.position[1]", sup.position[1], "m", "support y"),
            )
        else:
            self.support_position = None
        reference = frames_from_angles(
            model, {s.name: 0.0 for s in model.segments}, model.support.position, alg=NUMERIC
        )
        self.muscles: dict[str, MuscleConstants] = {}
        for mus in model.muscles:
            n, k = identifier(mus.name), f"muscles.{mus.name}"
            self.muscles[mus.name] = MuscleConstants(
                A=leaf(f"{n}_A", f"{k}.pcsa", mus.pcsa, "m^2", f"PCSA of {mus.name}"),
                sigma_min=leaf(f"{n}_smin", f"{k}.stress_min", mus.stress_min, "Pa", "sigma_min"),
                sigma_max=leaf(f"{n}_smax", f"{k}.stress_max", mus.stress_max, "Pa", "sigma_max"),
                path=mus.path.constants(model, n, k, leaf, reference),
                hill=_hill_constants(mus, n, k, leaf),
            )
        self.point_masses: list[tuple[str, Any, Any, Any]] = []
        for i, pm in enumerate(model.point_masses):
            k = f"point_masses[{i}]"
            self.point_masses.append(
                (
                    pm.body,
                    leaf(f"pm{i}_m", f"{k}.mass", pm.mass, "kg", f"point mass on {pm.body}"),
                    leaf(f"pm{i}_xi", f"{k}.at[0]", pm.at[0], "m", ""),
                    leaf(f"pm{i}_eta", f"{k}.at[1]", pm.at[1], "m", ""),
                )
            )
        self.loads: list[tuple[str, Any, Any, Any, Any]] = []
        for i, ld in enumerate(model.loads):
            k = f"loads[{i}]"
            self.loads.append(
                (
                    ld.body,
                    leaf(f"load{i}_xi", f"{k}.at[0]", ld.at[0], "m", ""),
                    leaf(f"load{i}_eta", f"{k}.at[1]", ld.at[1], "m", ""),
                    leaf(f"load{i}_Fx", f"{k}.force[0]", ld.force[0], "N", ""),
                    leaf(f"load{i}_Fy", f"{k}.force[1]", ld.force[1], "N", ""),
                )
            )

    @classmethod
    def numeric(cls, model: Model) -> ModelConstants:
        """The model's constants as numbers (SI)."""
        return cls(model, numeric_leaf)

    def lumped_inertia(self, segment: str) -> tuple[Any, Any, Any, Any]:
        """Mass, centre of mass (ξ, η) and inertia about it of a segment with its point
        masses lumped in (parallel-axis theorem). Without point masses, the segment's own."""
        s = self.segments[segment]
        extra = [(m, xi, eta) for body, m, xi, eta in self.point_masses if body == segment]
        if not extra:
            return s.m, s.xi_C, s.eta_C, s.J_C
        m = s.m + sum(e[0] for e in extra)
        xi = (s.m * s.xi_C + sum(e[0] * e[1] for e in extra)) / m
        eta = (s.m * s.eta_C + sum(e[0] * e[2] for e in extra)) / m
        J = s.J_C + s.m * ((s.xi_C - xi) ** 2 + (s.eta_C - eta) ** 2)
        J += sum(e[0] * ((e[1] - xi) ** 2 + (e[2] - eta) ** 2) for e in extra)
        return m, xi, eta, J
