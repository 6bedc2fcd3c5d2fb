"""Model constants as SymPy symbols, with their key paths, SI defaults and units.

Every constant of a model (masses, lengths, inertias, centres of mass, PCSA, point
coordinates, moment-arm coefficients, joint locations, gravity, stress bounds) becomes a
symbol during derivation, so the emitted kernels take it as a runtime parameter and a
sensitivity study changes parameters, not code (../shared/DESIGN.md, "Kernels").

Each :class:`Parameter` records the document key path it came from (the path
:func:`symbio.model.set_parameter` accepts), its SI value and unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symbio.model import ConstantMomentArm, EffectivePath, Model, PointsPath
from symbio.model.kinematics import frames, point_position
from symbio.model.names import identifier


@dataclass(frozen=True)
class Parameter:
    """One model constant: ``symbol`` in the equations, ``key`` in the model document,
    ``value`` in SI ``unit``."""

    symbol: sp.Symbol
    key: str
    value: float
    unit: str
    description: str = ""

    @property
    def name(self) -> str:
        return self.symbol.name


class ParameterSet:
    """Ordered collection of :class:`Parameter`, addressable by symbol name or key."""

    def __init__(self) -> None:
        self._items: dict[str, Parameter] = {}

    def add(self, name: str, key: str, value: float, unit: str, description: str = "") -> sp.Symbol:
        if name in self._items:
            raise ValueError(f"duplicate parameter symbol {name!r} ({key})")
        sym = sp.Symbol(name, real=True)
        self._items[name] = Parameter(sym, key, float(value), unit, description)
        return sym

    def __iter__(self):
        return iter(self._items.values())

    def __len__(self) -> int:
        return len(self._items)

    def __getitem__(self, name: str) -> Parameter:
        return self._items[name]

    def __contains__(self, name: object) -> bool:
        return name in self._items

    @property
    def symbols(self) -> list[sp.Symbol]:
        return [p.symbol for p in self]

    @property
    def values(self) -> list[float]:
        return [p.value for p in self]

    def by_key(self, key: str) -> Parameter:
        for p in self:
            if p.key == key:
                return p
        raise KeyError(key)

    def defaults(self) -> dict[sp.Symbol, float]:
        """Substitution dictionary symbol → SI default value."""
        return {p.symbol: p.value for p in self}


@dataclass
class SegmentSymbols:
    """Symbols of one segment: m, l, ξ_C, η_C, J_C (seed 004, Table 2)."""

    m: sp.Expr
    l: sp.Expr
    xi_C: sp.Expr
    eta_C: sp.Expr
    J_C: sp.Expr


@dataclass
class MuscleSymbols:
    """Symbols of one muscle: PCSA ``A``, path point coordinates and, for an effective
    path, per crossed joint the moment-arm coefficients (SI, highest power first) and the
    length offset ``l0``."""

    A: sp.Symbol
    points: list[tuple[str, sp.Expr, sp.Expr]]  # (body, ξ, η) origin, vias, insertion
    arms: dict[str, list[sp.Symbol]]
    l0: sp.Symbol | None
    sigma_min: sp.Symbol
    sigma_max: sp.Symbol


class ModelSymbols:
    """All symbols of a model's constants, built once per derivation.

    >>> from symbio.model import load_model
    >>> s = ModelSymbols(load_model("upper_limb"))
    >>> s.segments["S1"].m, s.parameters["S1_m"].value
    (S1_m, 3.2)
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        P = ParameterSet()
        self.parameters = P
        self.g = P.add("g", "model.gravity", model.gravity, "m/s^2", "gravity (along -Y)")
        self.segments: dict[str, SegmentSymbols] = {}
        for s in model.segments:
            n, k = identifier(s.name), f"segments.{s.name}"
            self.segments[s.name] = SegmentSymbols(
                m=P.add(f"{n}_m", f"{k}.mass", s.mass, "kg", f"mass of {s.name}"),
                l=P.add(f"{n}_l", f"{k}.length", s.length, "m", f"length of {s.name}"),
                xi_C=P.add(f"{n}_xiC", f"{k}.com[0]", s.com[0], "m", f"xi of CoM of {s.name}"),
                eta_C=P.add(f"{n}_etaC", f"{k}.com[1]", s.com[1], "m", f"eta of CoM of {s.name}"),
                J_C=P.add(
                    f"{n}_JC", f"{k}.inertia", s.inertia, "kg*m^2", f"inertia of {s.name} at CoM"
                ),
            )
        # joint locations on their parent: structural (distal end, support origin) or symbols
        self.joint_at: dict[str, tuple[sp.Expr, sp.Expr]] = {}
        self.joint_at_distal: dict[str, bool] = {}
        for j in model.joints:
            if j.parent == model.support.name:
                distal = j.at == (0.0, 0.0)
                base = (sp.Integer(0), sp.Integer(0))
            else:
                distal = j.at == (model.segment(j.parent).length, 0.0)
                base = (self.segments[j.parent].l, sp.Integer(0))
            self.joint_at_distal[j.name] = distal
            if distal:
                self.joint_at[j.name] = base
            else:
                n, k = f"{identifier(j.name)}_at", f"joints.{j.name}.at"
                self.joint_at[j.name] = (
                    P.add(f"{n}_xi", f"{k}[0]", j.at[0], "m", f"joint {j.name} on {j.parent}"),
                    P.add(f"{n}_eta", f"{k}[1]", j.at[1], "m", f"joint {j.name} on {j.parent}"),
                )
        sup = model.support
        if sup.motion == "fixed":
            self.support_position = (
                P.add("S0_x", "support.position[0]", sup.position[0], "m", "support x"),
                P.add("S0_y", "support.position[1]", sup.position[1], "m", "support y"),
            )
        else:
            self.support_position = None
        self.muscles: dict[str, MuscleSymbols] = {}
        for mus in model.muscles:
            self.muscles[mus.name] = self._muscle(P, mus)
        self.point_masses = []
        for i, pm in enumerate(model.point_masses):
            k = f"point_masses[{i}]"
            self.point_masses.append(
                (
                    pm.body,
                    P.add(f"pm{i}_m", f"{k}.mass", pm.mass, "kg", f"point mass on {pm.body}"),
                    P.add(f"pm{i}_xi", f"{k}.at[0]", pm.at[0], "m"),
                    P.add(f"pm{i}_eta", f"{k}.at[1]", pm.at[1], "m"),
                )
            )
        self.loads = []
        for i, ld in enumerate(model.loads):
            k = f"loads[{i}]"
            self.loads.append(
                (
                    ld.body,
                    P.add(f"load{i}_xi", f"{k}.at[0]", ld.at[0], "m"),
                    P.add(f"load{i}_eta", f"{k}.at[1]", ld.at[1], "m"),
                    P.add(f"load{i}_Fx", f"{k}.force[0]", ld.force[0], "N"),
                    P.add(f"load{i}_Fy", f"{k}.force[1]", ld.force[1], "N"),
                )
            )

    def _muscle(self, P: ParameterSet, mus) -> MuscleSymbols:
        n, k = identifier(mus.name), f"muscles.{mus.name}"
        A = P.add(f"{n}_A", f"{k}.pcsa", mus.pcsa, "m^2", f"PCSA of {mus.name}")
        lo = P.add(f"{n}_smin", f"{k}.stress_min", mus.stress_min, "Pa", "sigma_min")
        hi = P.add(f"{n}_smax", f"{k}.stress_max", mus.stress_max, "Pa", "sigma_max")
        points: list[tuple[str, sp.Expr, sp.Expr]] = []
        arms: dict[str, list[sp.Symbol]] = {}
        l0 = None
        path = mus.path
        if isinstance(path, PointsPath):
            names = ["O"] + [f"V{i + 1}" for i in range(len(path.points) - 2)] + ["I"]
            keys = ["origin"] + [f"via[{i}]" for i in range(len(path.points) - 2)] + ["insertion"]
            for pt, nm, kk in zip(path.points, names, keys, strict=True):
                points.append(
                    (
                        pt.body,
                        P.add(f"{n}_{nm}_xi", f"{k}.path.{kk}.at[0]", pt.at[0], "m"),
                        P.add(f"{n}_{nm}_eta", f"{k}.path.{kk}.at[1]", pt.at[1], "m"),
                    )
                )
        else:
            assert isinstance(path, EffectivePath)
            o = path.origin
            points.append(
                (
                    o.body,
                    P.add(f"{n}_O_xi", f"{k}.path.origin.at[0]", o.at[0], "m"),
                    P.add(f"{n}_O_eta", f"{k}.path.origin.at[1]", o.at[1], "m"),
                )
            )
            for c in path.crossings:
                ak = f"{k}.path.joints.{c.joint}.moment_arm"
                jn = identifier(c.joint)
                if isinstance(c.moment_arm, ConstantMomentArm):
                    arms[c.joint] = [
                        P.add(f"{n}_{jn}_r", f"{ak}.constant", c.moment_arm.value, "m")
                    ]
                else:
                    coeffs = c.moment_arm.coefficients
                    deg = len(coeffs) - 1
                    arms[c.joint] = [
                        P.add(
                            f"{n}_{jn}_c{deg - i}",
                            f"{ak}.coefficients[{i}]",
                            v,
                            f"m/rad^{deg - i}" if deg - i else "m",
                            f"moment-arm coefficient of {c.moment_arm.variable}^{deg - i}",
                        )
                        for i, v in enumerate(coeffs)
                    ]
            l0 = P.add(
                f"{n}_l0",
                f"{k}.path.l0",
                _reference_length(self.model, mus),
                "m",
                "effective length offset l0 (l = l0 - sum of integrals of r dtheta)",
            )
        return MuscleSymbols(A, points, arms, l0, lo, hi)


def _reference_length(model: Model, muscle) -> float:
    """Straight-line length origin → crossed joint centres at θ = 0 (a plausible l₀)."""
    theta = {j.name: 0.0 for j in model.joints}
    origin, _ = frames(model, theta)
    pts = [point_position(model, theta, muscle.path.origin)]
    pts += [origin[model.joint(c.joint).child] for c in muscle.path.crossings]
    return float(sum(((b - a) ** 2).sum() ** 0.5 for a, b in zip(pts[:-1], pts[1:], strict=True)))
