"""The ``effective`` path (seed 004, Figs. 3–5): from an effective origin to the insertion
body, keeping at each crossed joint a prescribed perpendicular distance r from the joint
centre — a cubic polynomial of the included angle (Table 1) or a constant (r_S = 25 mm).

Geometry (../shared/DESIGN.md, "Muscles"): the path is a chain of nodes — the origin
(radius 0), then one circle per crossed joint, centred on it, of radius r(θ) on the side
of the muscle's action, fixed on the body on the insertion side of the joint. Consecutive
nodes a → b are joined by their common tangent: with Δ = c_b − c_a, L = |Δ|, m̂ = R Δ̂ and
δ = ρ_b − ρ_a, the direction is w = √(1 − δ²/L²) Δ̂ − (δ/L) m̂ and the tangent points are
T = c − ρ n, n = R w::

        c_a ●───ρ_a──T_a ─────── w ──────▶ T_b──ρ_b── ● c_b

Node a receives +F w at T_a, node b −F w at T_b. The sign of ρ makes the moment about
each crossed joint of the forces on its distal side s r F, s = +1 for a flexor, −1 for an
extensor: ρ = −s r when the path crosses the joint outwards (parent → child), +s r inwards.

Length: the one that makes virtual work match, l = l₀ − Σₖ sₖ ∫₀^θₖ rₖ dθ, so that the
moment arm −∂l/∂θₖ is sₖ rₖ and v = −dl/dt = Σₖ sₖ rₖ θ̇ₖ (seed 004 eq. 24). The integral
is the polynomial's antiderivative in closed form.

>>> from symbio.model import load_model
>>> path = load_model("upper_limb").muscle("m4").path
>>> path.type, [c.joint for c in path.crossings]
('effective', ['S', 'E'])
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

from symbio.model.errors import ModelError
from symbio.model.paths.base import AppliedForce, Kinematics, Leaf, PathBase, PathGeometry
from symbio.model.reader import Table, check_quantity, parse_point
from symbio.model.types import Model, Point
from symbio.model.units import UnitError, check_unit_text

__all__ = [
    "ACTIONS",
    "ANGLE_VARIABLES",
    "ConstantMomentArm",
    "EffectivePath",
    "JointCrossing",
    "MomentArm",
    "PolynomialMomentArm",
]

Action = Literal["flexor", "extensor"]
AngleVariable = Literal["included_angle", "relative_angle"]
ANGLE_VARIABLES: tuple[str, ...] = ("included_angle", "relative_angle")
ACTIONS: tuple[str, ...] = ("flexor", "extensor")


@dataclass(frozen=True)
class ConstantMomentArm:
    """A moment arm of constant magnitude ``value`` [m], e.g. r_S = 25 mm (seed 004, §2)."""

    value: float
    variable: ClassVar[str] = "relative_angle"
    kind: ClassVar[str] = "const"

    @property
    def coefficients(self) -> tuple[float, ...]:
        return (self.value,)

    def magnitude(self, theta: float) -> float:
        """r at relative joint angle ``theta`` [rad]."""
        return self.value

    def scaled(self, k: float) -> ConstantMomentArm:
        return ConstantMomentArm(self.value * k)

    def to_document(self) -> dict[str, Any]:
        return {"constant": self.value}

    def leaves(self, name: str, key: str, leaf: Leaf) -> list:
        return [leaf(f"{name}_r", f"{key}.constant", self.value, "m", "")]


@dataclass(frozen=True)
class PolynomialMomentArm:
    """A moment-arm magnitude r(v) = Σ cₖ vᵏ, coefficients highest power first as in
    seed 004 eq. (1) (r = aα³ + bα² + cα + d), stored in SI: cₖ in m/radᵏ, so ``v`` is in
    rad. ``variable`` names the joint variable: the included angle α = π − θ or the
    relative angle θ."""

    coefficients: tuple[float, ...]
    variable: AngleVariable = "included_angle"
    kind: ClassVar[str] = "poly"

    @property
    def degree(self) -> int:
        return len(self.coefficients) - 1

    def variable_value(self, theta: float) -> float:
        """The polynomial variable [rad] at relative joint angle ``theta`` [rad]."""
        return math.pi - theta if self.variable == "included_angle" else theta

    def magnitude(self, theta: float) -> float:
        """r at relative joint angle ``theta`` [rad] (Horner's scheme)."""
        return horner(self.coefficients, self.variable_value(theta))

    def scaled(self, k: float) -> PolynomialMomentArm:
        return PolynomialMomentArm(tuple(x * k for x in self.coefficients), self.variable)

    def to_document(self) -> dict[str, Any]:
        return {
            "variable": self.variable,
            "degree": self.degree,
            "coefficients": list(self.coefficients),
        }

    def leaves(self, name: str, key: str, leaf: Leaf) -> list:
        deg = self.degree
        return [
            leaf(
                f"{name}_c{deg - i}",
                f"{key}.coefficients[{i}]",
                v,
                f"m/rad^{deg - i}" if deg - i else "m",
                f"moment-arm coefficient of {self.variable}^{deg - i}",
            )
            for i, v in enumerate(self.coefficients)
        ]


MomentArm = ConstantMomentArm | PolynomialMomentArm


def horner(coefficients, v: Any) -> Any:
    """Σ cₖ vᵏ, coefficients highest power first (numbers or symbols)."""
    r: Any = 0
    for c in coefficients:
        r = r * v + c
    return r


def arm_integral(coefficients, variable: str, theta: Any, pi: Any) -> Any:
    """∫₀^θ r(θ') dθ' of the polynomial r in ``variable``, in closed form: with R the
    antiderivative of r in its variable v, R(θ) − R(0) for v = θ and R(π) − R(π − θ) for
    the included angle v = π − θ."""
    deg = len(coefficients) - 1
    anti = [c / (deg - i + 1) for i, c in enumerate(coefficients)] + [0]
    if variable == "included_angle":
        return horner(anti, pi) - horner(anti, pi - theta)
    return horner(anti, theta)


@dataclass(frozen=True)
class JointCrossing:
    """How an effective path crosses one joint: the side it acts on and the magnitude
    of its moment arm. The signed moment arm is +r for a flexor, −r for an extensor."""

    joint: str
    action: Action
    moment_arm: MomentArm

    @property
    def sign(self) -> int:
        return 1 if self.action == "flexor" else -1

    def signed_moment_arm(self, theta: float) -> float:
        """Signed moment arm −∂l/∂θ [m] at relative angle ``theta`` of this joint [rad]."""
        return self.sign * self.moment_arm.magnitude(theta)


@dataclass(frozen=True)
class EffectivePath(PathBase):
    """Effective path (seed 004, Figs. 3–5): from an effective ``origin`` on one body to
    ``insertion_body``, keeping at each crossed joint the prescribed moment arm."""

    origin: Point
    insertion_body: str
    crossings: tuple[JointCrossing, ...]
    #: l₀ of the length l = l₀ − Σ ∫ r dθ [m] (``l0`` in a model file); None: derived
    #: (:meth:`constants`). A Hill-type unit needs the physical length, so it is settable.
    length_offset: float | None = None
    type: ClassVar[str] = "effective"

    # -- data ----------------------------------------------------------------------------
    @property
    def origin_body(self) -> str:
        return self.origin.body

    def sketch(self, kin: Kinematics, theta: dict[str, float]) -> dict[str, Any]:
        """The origin and, at each crossed joint, the circle of radius |r(θ)| that the
        line of action is tangent to."""
        circles = []
        for c in self.crossings:
            r = c.signed_moment_arm(float(theta.get(c.joint, 0.0)))
            circles.append((kin.joint_centre(c.joint), abs(float(r))))
        return {"origin": kin.point(self.origin.body, self.origin.at), "circles": circles}

    def crossing(self, joint: str) -> JointCrossing:
        for c in self.crossings:
            if c.joint == joint:
                return c
        raise KeyError(joint)

    def crossed_joints(self, model: Model) -> list[str]:
        return [c.joint for c in self.crossings]

    def body_points(self) -> tuple[Point, ...]:
        return (self.origin,)

    def describe(self, joint: str) -> str:
        c = self.crossing(joint)
        return f"{c.action}, {c.moment_arm.kind}"

    # -- model files ---------------------------------------------------------------------
    @classmethod
    def parse(cls, table: Table, model: Model) -> EffectivePath:
        """``origin = {body, at}``, ``insertion = {body}``, ``joints.J = {action,
        moment_arm}`` for every joint between them, optional ``l0`` (the length at θ = 0 of
        every crossed joint, which the moment arms integrate from); checked over the
        joints' ranges."""
        bodies = list(model.body_names)
        origin = parse_point(table.raw("origin"), table.key("origin"), bodies)
        insertion = parse_point(
            table.raw("insertion"), table.key("insertion"), bodies, need_at=False
        )
        jt = table.table("joints")
        spanned = model.joints_between(origin.body, insertion.body)
        if not spanned:
            raise ModelError(
                f"origin and insertion are both on '{origin.body}'; the path crosses no joint",
                key=table.key("insertion"),
            )
        crossings = []
        for jname in list(jt.data):
            if jname not in spanned:
                raise jt.error(
                    jname,
                    f"the path from '{origin.body}' to '{insertion.body}' does not cross joint "
                    f"'{jname}'; it crosses {', '.join(spanned)}",
                )
            c = jt.table(jname)
            action = c.string("action", choices=ACTIONS)
            arm = _parse_moment_arm(c.raw("moment_arm"), c.key("moment_arm"))
            c.finish()
            crossings.append(JointCrossing(joint=jname, action=action, moment_arm=arm))  # type: ignore[arg-type]
        missing = [j for j in spanned if j not in jt.data]
        if missing:
            raise ModelError(
                f"the path from '{origin.body}' to '{insertion.body}' crosses "
                f"{', '.join(spanned)}; give a moment arm and action for {', '.join(missing)}",
                key=jt.path,
            )
        l0 = table.quantity("l0", "length", None, positive=True) if table.has("l0") else None
        table.finish()
        crossings.sort(key=lambda c: spanned.index(c.joint))
        path = cls(origin=origin, insertion_body=insertion.body, crossings=tuple(crossings),
                   length_offset=l0)
        path.validate(model, table.path)
        return path

    def validate(self, model: Model, key: str) -> None:
        """The wrapping construction exists over the joints' ranges: each moment arm is
        non-negative, the effective origin lies outside the first joint's circle, and
        consecutive circles have a common tangent (their centres, fixed on the body
        between them, are farther apart than the difference of signed radii)."""
        walk = model.walk(self.origin_body, self.insertion_body)
        radii: list[tuple[float, float]] = []  # (r_min, r_max) over the joint's range
        for jname, _ in walk:
            c = self.crossing(jname)
            lo, hi = model.joint(jname).range
            rs = [c.moment_arm.magnitude(lo + (hi - lo) * i / 180) for i in range(181)]
            if min(rs) < 0:
                raise ModelError(
                    f"the moment arm about {jname} is negative ({min(rs) * 1e3:.3g} mm) within "
                    f"the joint's range {math.degrees(lo):g}..{math.degrees(hi):g} deg; narrow "
                    "the joint's range or correct the polynomial",
                    key=f"{key}.joints.{jname}.moment_arm",
                )
            radii.append((min(rs), max(rs)))

        def centre(jname: str, body: str) -> tuple[float, float]:
            j = model.joint(jname)
            return j.at if j.parent == body else (0.0, 0.0)

        j0 = walk[0][0]
        d = math.dist(self.origin.at, centre(j0, self.origin_body))
        if not d > radii[0][1]:
            raise ModelError(
                f"the effective origin is {d * 1e3:.3g} mm from joint {j0}, inside its largest "
                f"moment arm ({radii[0][1] * 1e3:.3g} mm over the joint's range): no line "
                "through it keeps that moment arm; move the origin farther from the joint",
                key=f"{key}.origin",
            )
        for k in range(len(walk) - 1):
            (ja, out_a), (jb, out_b) = walk[k], walk[k + 1]
            body = model.joint(ja).child if out_a else model.joint(ja).parent
            dist = math.dist(centre(ja, body), centre(jb, body))
            sa, sb = self.crossing(ja).sign, self.crossing(jb).sign
            ea, eb = (-sa if out_a else sa), (-sb if out_b else sb)
            worst = max(abs(eb * rb - ea * ra) for ra in radii[k] for rb in radii[k + 1])
            if not dist > worst:
                raise ModelError(
                    f"joints {ja} and {jb} are {dist * 1e3:.3g} mm apart, too close for their "
                    f"moment arms (up to {worst * 1e3:.3g} mm combined): the path has no common "
                    "tangent",
                    key=f"{key}.joints",
                )

    def to_document(self) -> dict[str, Any]:
        return {
            "type": self.type,
            "origin": {"body": self.origin.body, "at": [float(v) for v in self.origin.at]},
            "insertion": {"body": self.insertion_body},
            "joints": {
                c.joint: {"action": c.action, "moment_arm": c.moment_arm.to_document()}
                for c in self.crossings
            },
            **({} if self.length_offset is None else {"l0": self.length_offset}),
        }

    def scaled(self, length_factor: Callable[[str], float], model: Model) -> EffectivePath:
        f = length_factor(self.origin.body)
        origin = Point(self.origin.body, (self.origin.at[0] * f, self.origin.at[1] * f))
        crossings = [
            JointCrossing(
                c.joint, c.action, c.moment_arm.scaled(length_factor(model.joint(c.joint).child))
            )
            for c in self.crossings
        ]
        # a set l₀ scales with the body of the origin (as the origin's coordinates do)
        l0 = None if self.length_offset is None else self.length_offset * f
        return EffectivePath(origin, self.insertion_body, tuple(crossings), l0)

    # -- constants and geometry ----------------------------------------------------------
    def constants(
        self, model: Model, name: str, key: str, leaf: Leaf, reference: Kinematics
    ) -> EffectiveConstants:
        """Origin (ξ, η), per crossed joint the moment-arm coefficients (SI, highest power
        first) and the length offset l₀ (default: the straight-line length from the
        origin through the crossed joint centres at θ = 0)."""
        from symbio.model.names import identifier

        o = self.origin
        origin = (
            o.body,
            leaf(f"{name}_O_xi", f"{key}.path.origin.at[0]", o.at[0], "m", ""),
            leaf(f"{name}_O_eta", f"{key}.path.origin.at[1]", o.at[1], "m", ""),
        )
        arms = {
            c.joint: c.moment_arm.leaves(
                f"{name}_{identifier(c.joint)}", f"{key}.path.joints.{c.joint}.moment_arm", leaf
            )
            for c in self.crossings
        }
        l0 = leaf(
            f"{name}_l0",
            f"{key}.path.l0",
            self._reference_length(model, reference),
            "m",
            "effective length offset l0 (l = l0 - sum of integrals of r dtheta)",
        )
        return EffectiveConstants(origin, arms, l0)

    def _reference_length(self, model: Model, ref: Kinematics) -> float:
        """The set l₀, or the straight-line length origin → crossed joint centres at θ = 0
        (a plausible l₀)."""
        if self.length_offset is not None:
            return self.length_offset
        alg = ref.alg
        pts = [ref.point(self.origin.body, self.origin.at)]
        pts += [ref.point(model.joint(c.joint).child, (0.0, 0.0)) for c in self.crossings]
        return float(
            sum(float(alg.norm(alg.sub(b, a))) for a, b in zip(pts[:-1], pts[1:], strict=True))
        )

    def geometry(self, model: Model, kin: Kinematics, c: EffectiveConstants) -> PathGeometry:
        alg = kin.alg
        body, xi, eta = c.origin
        nodes: list[tuple[str, tuple, Any]] = [(body, kin.point(body, (xi, eta)), 0)]
        arms: dict[str, Any] = {}
        length = c.l0
        for joint, outward in model.walk(self.origin_body, self.insertion_body):
            cr = self.crossing(joint)
            variable = cr.moment_arm.variable
            theta = kin.relative_angle(joint)
            v = alg.pi - theta if variable == "included_angle" else theta
            r = horner(c.arms[joint], v)
            rho = -cr.sign * r if outward else cr.sign * r
            j = model.joint(joint)
            on = j.child if outward else j.parent
            nodes.append((on, kin.joint_centre(joint), rho))
            arms[joint] = cr.sign * r
            length = length - cr.sign * arm_integral(c.arms[joint], variable, theta, alg.pi)
        forces: list[AppliedForce] = []
        for (ba, ca, ra), (bb, cb, rb) in zip(nodes[:-1], nodes[1:], strict=True):
            delta = alg.sub(cb, ca)
            L = alg.norm(delta)
            d_hat = alg.scale(1 / L, delta)
            m_hat = alg.perp(d_hat)
            s = -(rb - ra) / L
            w = alg.add(alg.scale(alg.sqrt(1 - s**2), d_hat), alg.scale(s, m_hat))
            n = alg.perp(w)
            forces.append(AppliedForce(ba, alg.sub(ca, alg.scale(ra, n)), w))
            forces.append(AppliedForce(bb, alg.sub(cb, alg.scale(rb, n)), alg.scale(-1, w)))
        return PathGeometry(forces, length, arms)


@dataclass
class EffectiveConstants:
    """The constants of an effective path: origin (body, ξ, η), moment-arm coefficients per
    crossed joint, length offset l₀ (symbols or numbers)."""

    origin: tuple[str, Any, Any]
    arms: dict[str, list]
    l0: Any


def _parse_moment_arm(value: Any, key: str) -> MomentArm:
    if not isinstance(value, dict):
        return ConstantMomentArm(check_quantity(value, "length", key, nonnegative=True))
    t = Table(value, key)
    if t.has("constant"):
        c = ConstantMomentArm(t.quantity("constant", "length", nonnegative=True))
        t.finish()
        return c
    variable = t.string("variable", "included_angle", choices=ANGLE_VARIABLES)
    variable_unit = t.string("variable_unit", "rad")
    value_unit = t.string("unit", "m")
    for name, unit in (("variable_unit", variable_unit), ("unit", value_unit)):
        try:  # before the units library evaluates them (see symbio.model.units)
            check_unit_text(unit)
        except UnitError as exc:
            raise t.error(name, str(exc)) from None
    degree = t.integer("degree", 3, minimum=0)
    coeffs = t.array("coefficients")
    if len(coeffs) != degree + 1:
        raise t.error(
            "coefficients",
            f"a degree-{degree} polynomial needs {degree + 1} coefficients "
            f"(highest power first), got {len(coeffs)}",
        )
    si: list[float] = []
    for i, c in enumerate(coeffs):
        power = degree - i
        ck = f"{t.key('coefficients')}[{i}]"
        if isinstance(c, str):
            si.append(check_quantity(c, "length", ck, per_angle_power=power))
        else:
            unit = f"{value_unit} / ({variable_unit})**{power}" if power else value_unit
            scale = check_quantity(f"1 {unit}", "length", t.key("unit"), per_angle_power=power)
            x = check_quantity(c, "length", ck) * scale
            if not math.isfinite(x):
                raise ModelError(f"expected a finite coefficient, got {c!r}", key=ck)
            si.append(x)
    t.finish()
    return PolynomialMomentArm(coefficients=tuple(si), variable=variable)  # type: ignore[arg-type]
