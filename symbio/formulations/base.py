"""The formulation: one coordinate set of one model, from its equations to its numbers.

A :class:`Formulation` owns everything that depends on the choice of coordinates:

- its symbols, frames and equations (:meth:`~Formulation.derive`, SymPy, seed 004 §3) —
  a :class:`ProjectedEquations` (minimal coordinates: M̄q̈ + d̄ = f̄_g + B̄σ, eq. 10) or
  a :class:`ConstrainedEquations` (dependent coordinates with multipliers: M q̈ = f_g +
  Bσ − Cᵀλ, Φ = 0, eqs. 2, 13/19);
- its kernel bundle (:meth:`~Formulation.kernel_specs`: which matrices the emitted kernels
  compute, with what arguments);
- the map from a motion to its own q, q̇, q̈ (:meth:`~Formulation.coordinates`);
- its static-optimization equations from the kernels (:meth:`~Formulation.frame_equations`:
  B σ = rhs, or B σ − Cᵀλ = rhs: eqs. 20, 21) and its joint reactions
  (:meth:`~Formulation.reactions`);
- the same equations from the emitted CasADi functions, as expressions of one frame's
  kernel arguments (:meth:`~Formulation.symbolic_equations`,
  :meth:`~Formulation.symbolic_velocities`), from which the NLPs of static optimization
  are built.

Nothing is inverted or solved symbolically (../shared/DESIGN.md, "Expression swell").
The concrete coordinate sets are the modules of :mod:`symbio.formulations.sets`.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from symbio.formulations._sympy import sp
from symbio.formulations.identifiers import Identifier, check_unique
from symbio.formulations.parameters import ModelSymbols
from symbio.geometry.frames import Frames
from symbio.model import Model
from symbio.model.paths import PathGeometry

__all__ = [
    "ConstrainedEquations",
    "Lazy",
    "ConstrainedFormulation",
    "Equations",
    "Formulation",
    "FrameEquations",
    "KernelSpec",
    "ProjectedEquations",
    "SupportMotion",
]

#: the support inputs of every kernel, in order: r_S, ṙ_S, r̈_S
SUPPORT_INPUTS = ("xS", "yS", "xS_d", "yS_d", "xS_dd", "yS_dd")
#: the inputs of one external load, after the support's in ``s`` (global frame): force,
#: point of application and free moment
LOAD_INPUTS = ("Fx", "Fy", "Px", "Py", "Mz")


@dataclass
class ExternalInputs:
    """The input symbols of one external load (:class:`symbio.model.ExternalLoad`) on
    ``body``: ``force`` (F_x, F_y), ``point`` (P_x, P_y), ``moment`` M_z."""

    body: str
    force: tuple
    point: tuple
    moment: Any

    @property
    def symbols(self) -> list:
        return [*self.force, *self.point, self.moment]


def load_input_names(model: Model) -> list[str]:
    """The names of the external loads' inputs in ``s``, in order (after the support's)."""
    from symbio.model.names import identifier

    return [f"e_{identifier(e.name)}_{c}" for e in model.external_loads for c in LOAD_INPUTS]


def R90() -> Any:
    """Rotation by +90° (counter-clockwise) as a SymPy matrix."""
    return sp.Matrix([[0, -1], [1, 0]])


@dataclass
class SupportMotion:
    """Position, velocity and acceleration of the support origin (2-vectors), and the
    input symbols among them (empty for a fixed support, whose position is a parameter)."""

    r: Any
    rd: Any
    rdd: Any
    inputs: list
    #: the external loads' input symbols (``s`` after the support's six)
    loads: list[ExternalInputs] = field(default_factory=list)

    @staticmethod
    def of(symbols: ModelSymbols) -> SupportMotion:
        model = symbols.model
        names = iter(load_input_names(model))
        loads = []
        for e in model.external_loads:
            fx, fy, px, py, mz = (sp.Symbol(next(names), real=True) for _ in LOAD_INPUTS)
            loads.append(ExternalInputs(e.body, (fx, fy), (px, py), mz))
        if symbols.support_position is not None:
            zero = sp.zeros(2, 1)
            return SupportMotion(sp.Matrix(symbols.support_position), zero, zero, [], loads)
        r = [sp.Symbol(n, real=True) for n in SUPPORT_INPUTS[:2]]
        rd = [sp.Symbol(n, real=True) for n in SUPPORT_INPUTS[2:4]]
        rdd = [sp.Symbol(n, real=True) for n in SUPPORT_INPUTS[4:]]
        return SupportMotion(sp.Matrix(r), sp.Matrix(rd), sp.Matrix(rdd), r + rd + rdd, loads)

    def time_derivative(self, expr: Any, q: Sequence, qd: Sequence) -> Any:
        """d/dt of an expression of q and r_S (chain rule; no explicit time)."""
        out = expr.jacobian(list(q)) * sp.Matrix(qd)
        if self.inputs:
            out += expr.jacobian(list(self.r)) * self.rd
        return out


@dataclass
class KernelSpec:
    """One kernel of a formulation's bundle: its name (without the formulation prefix),
    what it computes, the argument vectors it uses and its named outputs (matrices);
    ``intermediates`` are assignments evaluated first (structured forms, e.g. recursive
    inverse dynamics) and ``references`` gives, for an output written in them, the
    expanded expression of the equations it must equal (made when called: tests compare
    the two; emission never needs them)."""

    name: str
    doc: str
    uses: tuple[str, ...]
    outputs: list[tuple[str, Any]]
    intermediates: list[tuple[Any, Any]] = field(default_factory=list)
    references: dict[str, Callable[[], Any]] = field(default_factory=dict)
    #: output → the kernel (name) that computes the same output: its program is reused
    parts: dict[str, str] = field(default_factory=dict)


class Lazy:
    """A field of :class:`Equations` made on first access (``make()``, then kept): the
    expanded forms a structured kernel does not need (M̄ = DᵀMD, d̄ = DᵀMγ, …), derived
    only when someone reads them."""

    __slots__ = ("make",)

    def __init__(self, make: Callable[[], Any]) -> None:
        self.make = make


@dataclass(repr=False, eq=False)  # repr names, == is identity: no lazy form made
class Equations:
    """SymPy equations of one model in one coordinate set.

    Attributes are SymPy matrices in the coordinates ``q``, velocities ``qd``,
    accelerations ``qdd``, support inputs ``support`` (r_S, ṙ_S, r̈_S when prescribed),
    muscle stresses ``sigma`` and the model parameters ``symbols.parameters``; ``muscles``
    holds each muscle's path geometry (forces per unit tension, length, moment arms) and
    ``reactions`` the force on each segment from its parent at its proximal joint (global
    frame) as an expression of q, q̇, q̈, σ (and the multipliers, where there are).
    """

    model: Model
    formulation: Formulation
    symbols: ModelSymbols
    q: list
    qd: list
    qdd: list
    coordinate_names: list[str]
    support: SupportMotion
    sigma: list
    mass_matrix: Any
    velocity_terms: Any
    gravity: Any
    B: Any
    frames: Frames
    muscles: list[PathGeometry]
    reactions: dict[str, Any]
    derivation_seconds: float = 0.0
    #: structured forms the derivation made on its way, kernel output → (matrix written in
    #: intermediates, their assignments): "B", "reactions"
    programs: dict[str, tuple[Any, list]] = field(default_factory=dict)

    def __repr__(self) -> str:
        """One line naming the model, the set and the sizes: it derives nothing (printing
        the fields would make every lazy form and print matrices of thousands of terms).

        >>> from symbio.model import load_model
        >>> from symbio.formulations import derive
        >>> derive(load_model("upper_limb"), "absolute_angles")  # doctest: +ELLIPSIS
        <ProjectedEquations: upper_limb in absolute_angles coordinates, n = 2, 8 muscles, ...>
        """
        return (f"<{type(self).__name__}: {self.model.name} in {self.name} coordinates, "
                f"n = {self.n}, {len(self.sigma)} muscles, derived in "
                f"{self.derivation_seconds:.2f} s>")

    def __getattribute__(self, name: str) -> Any:
        value = object.__getattribute__(self, name)
        if type(value) is Lazy:  # derived on first access, then kept
            value = value.make()
            object.__setattr__(self, name, value)
        return value

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def name(self) -> str:
        """The formulation's name."""
        return self.formulation.name

    @property
    def multipliers(self) -> list:
        return []

    def muscle(self, name: str) -> PathGeometry:
        """The path geometry of the muscle called ``name``."""
        return self.muscles[[m.name for m in self.model.muscles].index(name)]

    def inverse_dynamics(self) -> Any:
        """The generalized force the muscles (and constraints) must provide: M q̈ + d − f_g."""
        return self.mass_matrix * sp.Matrix(self.qdd) + self.velocity_terms - self.gravity

    def muscle_lengths(self) -> Any:
        return sp.Matrix([g.length for g in self.muscles])

    def joint_rates(self) -> Any:
        """θ̇_J of every joint (model order): :meth:`Formulation.joint_rates`."""
        return self.formulation.joint_rates(self)

    def muscle_velocities(self) -> Any:
        """Shortening velocities v = −dl/dt (seed 004, eq. 24) as Σ_J r_J θ̇_J (DESIGN.md,
        invariant 4): a path's length is a function of the joint angles alone, and its
        moment arms r_J = −∂l/∂θ_J are already derived. (Differentiating l(q) instead
        would also need ∂l/∂r_S ṙ_S wherever q holds absolute positions — natural
        coordinates with a moving support — and costs a Jacobian of every length.)"""
        return self.moment_arm_matrix().T * self.joint_rates()

    def muscle_units(self) -> tuple[Any, Any, Any, Any]:
        """(gain, offset, l̃, ṽ), each m × 1: F = gain · a + offset of every muscle with a
        rigid tendon (seed 001 eqs. 13–14, :func:`symbio.model.hill.hill_force_terms`) from
        its length and lengthening velocity −v; an ideal force generator has gain A σ_max,
        offset 0 and, having no fibre, l̃ = 1, ṽ = 0."""
        from symbio.model.hill import hill_force_terms

        lengths, lengthening = self.muscle_lengths(), -self.muscle_velocities()
        out: list[list] = [[], [], [], []]
        for j, mus in enumerate(self.model.muscles):
            c = self.symbols.muscles[mus.name]
            if c.hill is None:
                terms = (c.A * c.sigma_max, sp.S.Zero, sp.S.One, sp.S.Zero)
            else:
                h = c.hill
                terms = hill_force_terms(lengths[j], lengthening[j], h.f0, h.l_opt, h.l_slack,
                                         h.alpha0, h.v_max, mus.physiology.curves,
                                         mus.physiology.passive_force, sp)
            for column, value in zip(out, terms, strict=True):
                column.append(value)
        return tuple(sp.Matrix(column) for column in out)

    def moment_arm_matrix(self) -> Any:
        """Signed moment arms (rows: joints in model order, columns: muscles)."""
        joints = [j.name for j in self.model.joints]
        return sp.Matrix([[g.moment_arms.get(j, 0) for g in self.muscles] for j in joints])

    def describe(self) -> list[tuple[str, str]]:
        """What the symbols are, for listings: (label, text) pairs."""
        items = [("q", f"[{', '.join(self.coordinate_names)}]  (qd, qdd: *_d, *_dd)")]
        if self.support.inputs:
            items.append(("support inputs", ", ".join(s.name for s in self.support.inputs)))
        items.append(("sigma", f"[{', '.join(s.name for s in self.sigma)}]"))
        return items

    def matrices(self) -> dict[str, Any]:
        """The named matrices of this form, for printing and emission."""
        return {
            "mass_matrix": self.mass_matrix,
            "velocity_terms": self.velocity_terms,
            "gravity": self.gravity,
            "B": self.B,
        }


@dataclass(repr=False, eq=False)  # repr names, == is identity: no lazy form made
class ProjectedEquations(Equations):
    """Minimal coordinates by the projective scheme (seed 004 §3.1): M̄ = DᵀMD,
    d̄ = DᵀMγ, f̄_g = Dᵀf_g, B̄ = DᵀB (eq. 10), with D = ∂g/∂q and γ = Ḋq̇ + η̈ (eqs. 8, 9)
    and the reactions λ* = E*ᵀ[f_g + Bσ − M(Dq̈ + γ)] of the augmented coordinates z*
    (eq. 11) opening the joints ``reaction_joints``. ``B_projected`` is DᵀB as in eq. (10)
    (``B`` the same matrix from the moment arms, cheaper to evaluate)."""

    D: Any = None
    gamma: Any = None
    E_star: Any = None
    lambda_star: Any = None
    B_projected: Any = None
    reaction_joints: list[str] = field(default_factory=list)

    def matrices(self) -> dict[str, Any]:
        out = super().matrices()
        out.update(D=self.D, gamma=self.gamma, E_star=self.E_star)
        return out


@dataclass(repr=False, eq=False)  # repr names, == is identity: no lazy form made
class ConstrainedEquations(Equations):
    """Dependent coordinates: M q̈ = f_g + Bσ − Cᵀλ with Φ(q, t) = 0, C = ∂Φ/∂q, and the
    acceleration constraint C q̈ = ``constraint_rhs`` (from Φ̈ = 0)."""

    constraints: Any = None
    constraint_jacobian: Any = None
    constraint_rhs: Any = None
    constraint_names: list[str] = field(default_factory=list)
    lambdas: list = field(default_factory=list)

    @property
    def multipliers(self) -> list:
        return self.lambdas

    def describe(self) -> list[tuple[str, str]]:
        return super().describe() + [
            ("multipliers", f"[{', '.join(s.name for s in self.lambdas)}]"),
            ("constraints", ", ".join(self.constraint_names)),
        ]

    def matrices(self) -> dict[str, Any]:
        out = super().matrices()
        out.update(
            constraints=self.constraints,
            constraint_jacobian=self.constraint_jacobian,
            constraint_rhs=self.constraint_rhs,
        )
        return out


@dataclass
class FrameEquations:
    """The static-optimization equations of K frames, in numbers: ``B σ = rhs`` (K, rows,
    m) and (K, rows), or with ``C`` (K, L, rows) ``B σ − Cᵀλ = rhs`` (λ free)."""

    B: np.ndarray
    rhs: np.ndarray
    C: np.ndarray | None = None

    @property
    def constrained(self) -> bool:
        return self.C is not None


def point_jacobian_force(
    frames: Frames, coords: Sequence, body: str, at: Sequence, force: Sequence
) -> Any:
    """Jᵀ f: the generalized force over ``coords`` of ``force`` applied at the local point
    ``at`` of ``body``, J the Jacobian of that point (virtual work)."""
    n = len(coords)
    if body in frames.fixed:
        return sp.zeros(n, 1)
    fr = frames[body]
    J_o = sp.Matrix(fr.origin).jacobian(list(coords))
    J_u = sp.Matrix(fr.u).jacobian(list(coords))
    J = J_o + at[0] * J_u + at[1] * (R90() * J_u)
    return J.T * sp.Matrix(force)


def applied_loads(symbols: ModelSymbols, frames: Frames) -> list[tuple]:
    """Every external force as (body, ξ, η, F_x, F_y) — a global force at a body-fixed
    local point: the model's constant loads, and each time-varying external load as its
    force at the body's origin plus a couple of its moment about that origin,
    M = M_z + (P − r_O) × F, as ±M ê_η at the local points (1, 0) and (0, 0) (ê_ξ × ê_η = 1,
    so the couple's moment is M). Every formulation applies them as body-fixed forces, the
    Jacobians of fixed local points, so the inputs P, F, M_z are never differentiated."""
    out = list(symbols.loads)
    alg = frames.alg
    for e in SupportMotion.of(symbols).loads:
        fr = frames[e.body]
        moment = e.moment + alg.cross(alg.sub(e.point, fr.origin), e.force)
        n = alg.perp(fr.u)
        out += [(e.body, 0, 0, e.force[0], e.force[1]),
                (e.body, 1, 0, moment * n[0], moment * n[1]),
                (e.body, 0, 0, -moment * n[0], -moment * n[1])]
    return out


def gravity_and_loads(
    model: Model, symbols: ModelSymbols, n: int, force_at_local, frames: Frames
) -> Any:
    """Generalized gravity (at each lumped centre of mass) and external loads (constant and
    time-varying: :func:`applied_loads`), with ``force_at_local(body, local point, force)``
    the generalized force of one force."""
    f = sp.zeros(n, 1)
    for seg in model.segments:
        m, xi, eta, _ = symbols.lumped_inertia(seg.name)
        f += force_at_local(seg.name, (xi, eta), (0, -m * symbols.g))
    for body, xi, eta, fx, fy in applied_loads(symbols, frames):
        f += force_at_local(body, (xi, eta), (fx, fy))
    return f


def local_point(frames: Frames, f) -> tuple:
    """The local coordinates (ξ, η) of the point of an :class:`AppliedForce` on its body:
    the path's own where it gives them, else from the global point."""
    return f.local if f.local is not None else frames[f.body].local(f.at)


def on_angle(frames: Frames, coords: Sequence):
    """``on_angle(joint, value)`` for :func:`distribution`: a generalized force ``value``
    on a joint's relative angle, brought to ``coords`` (its Jacobianᵀ)."""
    return lambda joint, value: sp.Matrix([frames.relative_angle(joint)]).jacobian(
        list(coords)).T * value


def distribution(
    model: Model, symbols: ModelSymbols, muscles, n: int, force_at, on_angle=None,
    force_at_local=None,
) -> Any:
    """B: column j is the generalized force of muscle j per unit stress (F = A σ), with
    ``force_at(body, global point, force)`` the generalized force of one force,
    ``force_at_local(body, local point, force)`` the same at a body-fixed point given by
    its local coordinates (used where the path gives them, when given) and
    ``on_angle(joint, value)`` that of a generalized force ``value`` on a joint angle
    (the work a force at a moving path point does along the point's own motion)."""
    cols = []
    for mus, geo in zip(model.muscles, muscles, strict=True):
        col = sp.zeros(n, 1)
        for f in geo.forces:
            if f.local is not None and force_at_local is not None:
                col += force_at_local(f.body, f.local, f.force)
            else:
                col += force_at(f.body, f.at, f.force)
            if f.along is not None:
                col += on_angle(f.joint, f.force[0] * f.along[0] + f.force[1] * f.along[1])
        cols.append(symbols.muscles[mus.name].A * col)
    return sp.Matrix.hstack(*cols) if cols else sp.zeros(n, 0)


class Formulation(ABC):
    """One coordinate set of one model (see the module docstring). Subclasses set
    ``name`` (its identifier, also the prefix of its kernels), ``aliases`` (other
    spellings accepted on the command line), ``title`` and ``order`` (its place among the
    sets); :mod:`symbio.formulations` finds them."""

    name: ClassVar[str]
    aliases: ClassVar[tuple[str, ...]] = ()
    title: ClassVar[str] = ""
    order: ClassVar[int] = 100

    def __init__(self, model: Model) -> None:
        self.model = model

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.model.name!r})"

    # ================================================================ derivation (SymPy)
    def derive(self, symbols: ModelSymbols | None = None) -> Equations:
        """The equations of the model in this coordinate set (timed). Raises
        :class:`~symbio.model.ModelError` when two of its symbols would share a name
        (:mod:`symbio.formulations.identifiers`)."""
        t0 = time.perf_counter()
        symbols = symbols or ModelSymbols(self.model)
        params = [(p.name, p.key, "kernel parameter") for p in symbols.parameters]
        check_unique(self.model, [*params, *self.identifiers()], self.name)
        eq = self._derive(symbols)
        extra = [(s.name, "", f"multiplier {s.name}") for s in eq.multipliers]
        check_unique(self.model, [*params, *self.identifiers(), *extra], self.name)
        eq.derivation_seconds = time.perf_counter() - t0
        return eq

    def identifiers(self) -> list[Identifier]:
        """The symbols this set makes from model names, as (name, model key, what):
        coordinates, their rates (``_d``, ``_dd``), muscle stresses and the support
        inputs (:func:`symbio.formulations.identifiers.check_identifiers`)."""
        out: list[Identifier] = []
        names, keys = self.coordinate_names(), self.coordinate_keys()
        for n, key in zip(names, keys, strict=True):
            for suffix, what in (("", "coordinate"), ("_d", "velocity"), ("_dd", "acceleration")):
                out.append((n + suffix, key, f"{what} {n + suffix}"))
        out += [
            (f"sigma_{m.name}", f"muscles.{m.name}", f"stress sigma_{m.name}")
            for m in self.model.muscles
        ]
        if self.model.support.motion != "fixed":
            out += [(n, "support.motion", f"support input {n}") for n in SUPPORT_INPUTS]
        names = iter(load_input_names(self.model))
        for e in self.model.external_loads:
            out += [(next(names), f"external_loads.{e.name}", f"external load input {c}")
                    for c in LOAD_INPUTS]
        return out

    def equation_row_names(self) -> list[str]:
        """Names of the rows of this set's static-optimization equations (20) or (21),
        after the coordinate each row is the equation of (reserve actuators are named so);
        by default the coordinates."""
        return self.coordinate_names()

    def coordinate_keys(self) -> list[str]:
        """The model key each coordinate is named after (for messages); default none."""
        return [""] * len(self.coordinate_names())

    @abstractmethod
    def _derive(self, symbols: ModelSymbols) -> Equations: ...

    @abstractmethod
    def coordinate_names(self) -> list[str]:
        """Names of the coordinates (also of their symbols), in order."""

    def coordinate_symbols(self) -> tuple[list, list, list]:
        """Symbols of q, q̇ (``<name>_d``) and q̈ (``<name>_dd``)."""
        names = self.coordinate_names()
        q = [sp.Symbol(n, real=True) for n in names]
        qd = [sp.Symbol(f"{n}_d", real=True) for n in names]
        qdd = [sp.Symbol(f"{n}_dd", real=True) for n in names]
        return q, qd, qdd

    def sigma_symbols(self) -> list:
        return [sp.Symbol(f"sigma_{m.name}", real=True) for m in self.model.muscles]

    def joint_rates(self, eq: Equations) -> Any:
        """θ̇_J of every joint (model order) by the chain rule: a relative angle depends on
        q alone (the support translates, it never turns)."""
        theta = sp.Matrix([eq.frames.relative_angle(j.name) for j in self.model.joints])
        return theta.jacobian(eq.q) * sp.Matrix(eq.qd)

    def namer(self, symbols: ModelSymbols, prefix: str):
        """(steps, let, let2) for a structured program: ``let(name, expr)`` appends the
        assignment of ``expr`` to a new intermediate symbol ``<prefix>_<name>`` and
        returns the symbol (an atom is returned as it is; an expression already named, or
        its negative, gives that symbol again; a name made twice is numbered, ``_2``, …);
        a name that would merge with one of the model's symbols is a
        :class:`~symbio.model.ModelError`."""
        from symbio.model import ModelError
        from symbio.model.names import identifier

        steps: list[tuple[Any, Any]] = []
        named: dict[Any, Any] = {}
        taken = {p.name: f"'{p.key}' (kernel parameter)" for p in symbols.parameters}
        taken.update({n: f"'{k}' ({what})" if k else what for n, k, what in self.identifiers()})

        def let(name: str, expr: Any) -> Any:
            expr = sp.sympify(expr)
            if expr.is_Atom:
                return expr
            if expr in named:
                return named[expr]
            if -expr in named:
                return -named[-expr]
            ident = base = f"{prefix}_{identifier(name)}"
            k = 1
            while taken.get(ident, "").startswith("intermediate"):  # numbered in turn
                k += 1
                ident = f"{base}_{k}"
            if ident in taken:  # one name, one symbol: it would merge two quantities
                raise ModelError(
                    f"{taken[ident]} and an intermediate of the {self.name} kernels "
                    f"({name}) both make the identifier '{ident}'; rename one of the names "
                    "they are made of",
                    file=self.model.source,
                )
            taken[ident] = f"intermediate {name}"
            sym = named[expr] = sp.Symbol(ident, real=True)
            steps.append((sym, expr))
            return sym

        def let2(name: str, v) -> tuple:
            return (let(f"{name}_x", v[0]), let(f"{name}_y", v[1]))

        return steps, let, let2

    # -- shared machinery: virtual work over the frames ----------------------------------
    def generalized_force_local(
        self, frames: Frames, coords: Sequence, body: str, at: Sequence, force: Sequence
    ) -> Any:
        """Generalized force (a column over ``coords``) of ``force`` applied at the local
        point ``at`` of ``body``: Jᵀ f, J the Jacobian of that body-fixed point."""
        return point_jacobian_force(frames, coords, body, at, force)

    def generalized_force(
        self, frames: Frames, coords: Sequence, body: str, at: Sequence, force: Sequence
    ) -> Any:
        """Generalized force of ``force`` applied at the global point ``at`` of ``body``
        (the body-fixed point that coincides with it)."""
        if body in frames.fixed:
            return sp.zeros(len(coords), 1)
        return self.generalized_force_local(frames, coords, body, frames[body].local(at), force)

    def gravity_and_loads(self, symbols: ModelSymbols, frames: Frames, coords: Sequence) -> Any:
        """Generalized gravity (at each lumped centre of mass) and constant external loads."""
        return gravity_and_loads(
            self.model,
            symbols,
            len(coords),
            lambda body, at, force: self.generalized_force_local(frames, coords, body, at, force),
            frames,
        )

    def muscle_geometry(self, symbols: ModelSymbols, frames: Frames) -> list[PathGeometry]:
        """Every muscle's path geometry in these frames, in model order."""
        return [
            m.path.geometry(self.model, frames, symbols.muscles[m.name].path)
            for m in self.model.muscles
        ]

    def named_forces(self, muscles: list[PathGeometry], let2) -> list[PathGeometry]:
        """``muscles`` with each force per unit tension (the pieces' unit vectors) an
        intermediate symbol pair (``let2``, :meth:`namer`): B and the reactions written in
        them are small; the assignments give their values."""
        import dataclasses

        out = []
        for mus, geo in zip(self.model.muscles, muscles, strict=True):
            forces = [dataclasses.replace(f, force=let2(f"w_{mus.name}_{k}", f.force))
                      for k, f in enumerate(geo.forces)]
            out.append(dataclasses.replace(geo, forces=forces))
        return out

    def distribution(self, symbols: ModelSymbols, frames: Frames, coords: Sequence, muscles) -> Any:
        """B: column j is the generalized force of muscle j per unit stress (F = A σ)."""
        return distribution(
            self.model,
            symbols,
            muscles,
            len(coords),
            lambda body, at, force: self.generalized_force(frames, coords, body, at, force),
            on_angle(frames, coords),
            lambda body, at, force: self.generalized_force_local(frames, coords, body, at, force),
        )

    # ============================================================ kernels (what to emit)
    def kernel_specs(self, eq: Equations) -> list[KernelSpec]:
        """The kernels of this coordinate set: the same names and roles in every set."""
        tau, steps = self.inverse_dynamics_program(eq)
        M, m_steps = self.mass_matrix_program(eq)
        d, d_steps = self.velocity_terms_program(eq)
        f_g, g_steps = self.gravity_program(eq)
        B, b_steps = self.muscle_matrix_program(eq)

        def refs(name: str, expanded: Callable[[], Any], structured: list) -> dict:
            return {name: expanded} if structured else {}

        specs = [
            KernelSpec(
                "mass_matrix", "mass matrix (M̄ = DᵀMD, M̂ or M)", ("q", "params"),
                [("M", M)], m_steps, refs("M", lambda: eq.mass_matrix, m_steps),
            ),
            KernelSpec(
                "velocity_terms",
                "velocity terms d̄ = DᵀMγ (zero in the DAE forms)",
                ("q", "qd", "s", "params"),
                [("d", d)], d_steps, refs("d", lambda: eq.velocity_terms, d_steps),
            ),
            KernelSpec(
                "gravity", "generalized gravity and external loads f_g",
                ("q", "s", "params") if self.model.external_loads else ("q", "params"),
                [("f_g", f_g)], g_steps, refs("f_g", lambda: eq.gravity, g_steps),
            ),
            KernelSpec(
                "muscle_matrix",
                "muscle distribution matrix B (per unit stress, F = Aσ)",
                ("q", "s", "params"),
                [("B", B)], b_steps, refs("B", lambda: eq.B, b_steps),
            ),
            KernelSpec(
                "inverse_dynamics",
                "M q̈ + d − f_g: the generalized force the muscles (and, in "
                "the DAE forms, the constraints) must provide",
                ("q", "qd", "qdd", "s", "params"),
                [("tau", tau)],
                steps, refs("tau", eq.inverse_dynamics, steps),
            ),
            KernelSpec(
                "static_terms",
                "all the static-optimization problem needs for one frame: "
                "tau = Mq̈ + d − f_g, B (and C in the DAE forms); eq. (20)/(21)",
                ("q", "qd", "qdd", "s", "params"),
                [("tau", tau), ("B", B)] + self._static_extra(eq),
                steps + b_steps,
                {**refs("tau", eq.inverse_dynamics, steps), **refs("B", lambda: eq.B, b_steps)},
                {"tau": "inverse_dynamics", "B": "muscle_matrix"},
            ),
            KernelSpec(
                "muscle_lengths",
                "muscle lengths l",
                ("q", "s", "params"),
                [("l", eq.muscle_lengths())],
            ),
            KernelSpec(
                "muscle_velocities",
                "muscle shortening velocities v = −dl/dt (eq. 24)",
                ("q", "qd", "s", "params"),
                [("v", eq.muscle_velocities())],
            ),
            *self._unit_kernels(eq),
            KernelSpec(
                "moment_arms",
                "signed moment arms −∂l/∂θ, rows joints "
                + ", ".join(j.name for j in self.model.joints),
                ("q", "s", "params"),
                [("r", eq.moment_arm_matrix())],
            ),
        ]
        specs += self._extra_kernels(eq)
        reactions, r_steps = self.reactions_program(eq)
        uses = ("q", "qd", "qdd", "s", "sigma") + (("lam",) if eq.multipliers else ()) + ("params",)
        specs.append(
            KernelSpec(
                "reactions",
                "force on each segment from its parent at its proximal joint "
                "(global x, y; rows per segment in model order)",
                uses,
                [("R", reactions)],
                r_steps, refs("R", lambda: self.reaction_matrix(eq), r_steps),
            )
        )
        return specs

    def reaction_matrix(self, eq: Equations) -> Any:
        """The reactions of ``eq`` stacked as the ``reactions`` kernel returns them: (x, y)
        of each segment in model order."""
        return sp.Matrix.vstack(
            *[eq.reactions[s.name] for s in self.model.segments if s.name in eq.reactions]
        )

    # Structured forms of some kernels (output, intermediate assignments); by default the
    # expanded equations themselves, no intermediates.
    def mass_matrix_program(self, eq: Equations) -> tuple[Any, list]:
        """(M, intermediates) as emitted."""
        return eq.mass_matrix, []

    def muscle_matrix_program(self, eq: Equations) -> tuple[Any, list]:
        """(B, intermediates) as emitted."""
        if "B" in eq.programs:  # (not eq.B: a lazy field, built only when asked)
            return eq.programs["B"]
        return eq.B, []

    def velocity_terms_program(self, eq: Equations) -> tuple[Any, list]:
        """(d, intermediates) as emitted."""
        return eq.velocity_terms, []

    def gravity_program(self, eq: Equations) -> tuple[Any, list]:
        """(f_g, intermediates) as emitted."""
        return eq.gravity, []

    def reactions_program(self, eq: Equations) -> tuple[Any, list]:
        """(stacked reactions, intermediates) as emitted."""
        if "reactions" in eq.programs:
            return eq.programs["reactions"]
        return self.reaction_matrix(eq), []

    def _unit_kernels(self, eq: Equations) -> list[KernelSpec]:
        """``muscle_units`` when a muscle has a Hill unit: F = gain · a + offset and the
        normalized fibre length and velocity (rigid tendon; seed 001 eqs. 13–14)."""
        if not any(m.physiology is not None for m in self.model.muscles):
            return []
        gain, offset, l_tilde, v_tilde = eq.muscle_units()
        return [KernelSpec(
            "muscle_units",
            "Hill-type units with a rigid tendon: F = gain a + offset [N], fibre length "
            "l/l_opt and velocity v/(v_max l_opt) (ideal generators: gain A sigma_max, "
            "offset 0, 1, 0)",
            ("q", "qd", "s", "params"),
            [("gain", gain), ("offset", offset), ("l_tilde", l_tilde), ("v_tilde", v_tilde)],
        )]

    def inverse_dynamics_program(self, eq: Equations) -> tuple[Any, list]:
        """(τ = M q̈ + d − f_g, intermediate assignments) as emitted."""
        return eq.inverse_dynamics(), []

    def _static_extra(self, eq: Equations) -> list[tuple[str, Any]]:
        return []

    def _extra_kernels(self, eq: Equations) -> list[KernelSpec]:
        return []

    # ===================================================== runtime (NumPy, from kernels)
    @abstractmethod
    def coordinates(self, trajectory) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q̇, q̈) of this set, each (K, n), for a :class:`~symbio.motion.Trajectory`."""

    def point_coordinates(self) -> list[tuple[str, tuple[float, float]]] | None:
        """The body points ``(body, (ξ, η))`` whose positions are this set's coordinates,
        all of them (the natural coordinates' basic points), or None when the
        coordinates are not points alone (angles; centres of mass with angles)."""
        return None

    def kernel(self, kernels, name: str):
        """This set's kernel ``name`` from a loaded kernel package."""
        return getattr(kernels, f"{self.name}_{name}")

    def frame_equations(self, kernels, trajectory, params=None) -> FrameEquations:
        """The static-optimization equations of every frame of ``trajectory`` (eq. 20)."""
        q, qd, qdd = self.coordinates(trajectory)
        tau, B = self.kernel(kernels, "static_terms")(
            q, qd, qdd, trajectory.support_inputs(), params=params
        )
        return FrameEquations(B, tau[:, :, 0])

    def kernel_arguments(self, trajectory) -> dict[str, np.ndarray]:
        """The kernels' per-frame arguments for ``trajectory``: q, qd, qdd (this set's
        coordinates) and s (the support inputs), each (K, ·) — what
        :meth:`frame_equations` passes to the kernels (``params`` aside)."""
        q, qd, qdd = self.coordinates(trajectory)
        return {"q": q, "qd": qd, "qdd": qdd, "s": trajectory.support_inputs()}

    # ============================================ runtime (CasADi, from emitted functions)
    def function(self, functions, name: str):
        """This set's CasADi Function ``name`` from a kernel package's CasADi target
        (a mapping name → casadi.Function, as ``load("casadi")`` gives)."""
        return functions[f"{self.name}_{name}"]

    def symbolic_equations(self, functions):
        """The static-optimization equations of one frame from the emitted CasADi
        functions: a callable ``(q, qd, qdd, s, params) → (B, rhs, C)`` of CasADi column
        vectors (SX, MX or DM) giving CasADi expressions; C is None for eq. (20)
        ``B σ = rhs``, the constraint Jacobian for eq. (21) ``B σ − Cᵀλ = rhs``. The
        numbers are those of :meth:`frame_equations` (same kernels, another printer).
        The functions are looked up when the callable is first called."""
        return self._symbolic_terms(functions)

    def _symbolic_terms(self, functions):
        """(q, qd, qdd, s, params) → (B, rhs, C or None) from ``<set>_static_terms``."""

        def terms(q, qd, qdd, s, params):
            tau, B = self.function(functions, "static_terms")(q, qd, qdd, s, params)
            return B, tau, None

        return terms

    def symbolic_velocities(self, functions):
        """The shortening velocities of one frame from the emitted CasADi functions: a
        callable ``(q, qd, s, params) → v`` (m × 1), as :meth:`shortening_velocities`."""

        def velocities(q, qd, s, params):
            return self.function(functions, "muscle_velocities")(q, qd, s, params)

        return velocities

    def shortening_velocities(self, kernels, trajectory, params=None) -> np.ndarray:
        """v = −dl/dt of every muscle, (K, m) (seed 004 eq. 24)."""
        q, qd, _ = self.coordinates(trajectory)
        v = self.kernel(kernels, "muscle_velocities")(
            q, qd, trajectory.support_inputs(), params=params
        )
        return v[:, :, 0]

    def reactions(
        self,
        kernels,
        trajectory,
        sigma: np.ndarray,
        multipliers: np.ndarray | None = None,
        params=None,
    ) -> dict[str, np.ndarray]:
        """Force on each segment from its parent at its proximal joint, (K, 2) per joint
        (global x, y), for stresses ``sigma`` (K, m) (and multipliers, where there are)."""
        q, qd, qdd = self.coordinates(trajectory)
        s = trajectory.support_inputs()
        R = self._reaction_rows(kernels, q, qd, qdd, s, sigma, multipliers, params)
        return {
            self.model.parent_joint(seg.name).name: R[:, 2 * i : 2 * i + 2, 0]
            for i, seg in enumerate(self.model.segments)
        }

    def _reaction_rows(self, kernels, q, qd, qdd, s, sigma, multipliers, params) -> np.ndarray:
        return self.kernel(kernels, "reactions")(q, qd, qdd, s, sigma, params=params)


class ConstrainedFormulation(Formulation):
    """Dependent coordinates with multipliers (:class:`ConstrainedEquations`): the
    constraint kernels, and eq. (21) B σ − Cᵀλ = M q̈ − f_g for static optimization."""


    def _static_extra(self, eq: ConstrainedEquations) -> list[tuple[str, Any]]:
        return [("C", eq.constraint_jacobian)]

    def _extra_kernels(self, eq: ConstrainedEquations) -> list[KernelSpec]:
        return [
            KernelSpec(
                "constraints", "constraint residuals Φ", ("q", "s", "params"),
                [("Phi", eq.constraints)],
            ),
            KernelSpec(
                "constraint_jacobian", "constraint Jacobian C = ∂Φ/∂x", ("q", "s", "params"),
                [("C", eq.constraint_jacobian)],
            ),
            KernelSpec(
                "constraint_rhs", "right-hand side of C ẍ = rhs", ("q", "qd", "s", "params"),
                [("rhs", eq.constraint_rhs)],
            ),
        ]

    def _symbolic_terms(self, functions):
        """Eq. (21) from ``<set>_static_terms``: (B, rhs = M q̈ − f_g, C)."""

        def terms(q, qd, qdd, s, params):
            b, B, C = self.function(functions, "static_terms")(q, qd, qdd, s, params)
            return B, b, C

        return terms

    def frame_equations(self, kernels, trajectory, params=None) -> FrameEquations:
        """Eq. (21): B σ − Cᵀ λ = M q̈ − f_g, λ free."""
        q, qd, qdd = self.coordinates(trajectory)
        b, B, C = self.kernel(kernels, "static_terms")(
            q, qd, qdd, trajectory.support_inputs(), params=params
        )
        return FrameEquations(B, b[:, :, 0], C)

    def _reaction_rows(self, kernels, q, qd, qdd, s, sigma, multipliers, params) -> np.ndarray:
        return self.kernel(kernels, "reactions")(q, qd, qdd, s, sigma, multipliers, params=params)
