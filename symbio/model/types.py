"""Typed, validated description of a planar musculoskeletal tree model.

Everything here is plain data in SI units (kg, m, s, rad, Pa); nothing here knows about
SymPy, templates or solvers. A :class:`Model` is built from a TOML file by
:func:`symbio.model.load_model` and written back by
:func:`symbio.model.model_to_document`.

Sign conventions (seed 004, eq. 3; ../shared/DESIGN.md)::

        y ▲                       A local point (ξ, η) of segment i, whose proximal
          │   S (proximal joint)   joint is P, sits at
          │   ●                       x = x_P + ξ sin φᵢ + η cos φᵢ
          │   │ ╲ φᵢ                  y = y_P − ξ cos φᵢ + η sin φᵢ
          │   │  ╲ ξ (along the segment, towards its distal end)
          │   ▼   ●  distal end (ξ = l, η = 0)
          └────────────▶ x (anterior)

- φᵢ is *absolute*: the deviation of segment i from the vertical downward direction,
  positive counter-clockwise (towards +x, i.e. flexion for a limb facing +x).
- The *relative* angle of joint J is θ_J = φ_child − φ_parent (the support does not rotate,
  so φ_support = 0). The *included* angle is α_J = π − θ_J (π at full extension).
- A flexor at joint J has a positive moment arm (it shortens when θ_J grows); an extensor
  a negative one. Effective moment-arm polynomials give the magnitude r(·) ≥ 0.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from symbio.model.functions import AngleFunction
    from symbio.model.hill import HillUnit
    from symbio.model.paths import PathBase

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class Point:
    """A point fixed on a body: local coordinates ``at = (ξ, η)`` in metres.

    On a segment, (ξ, η) is measured in the segment frame (origin at its proximal joint,
    ξ towards the distal end). On the support, it is measured in the support's
    non-rotating frame, parallel to the global axes, from the support origin.
    """

    body: str
    at: Vec2
    #: out-of-plane position [m] (global z; constant in a planar model): a path piece
    #: between points at different z is longer by it, as OpenSim computes it
    z: float = 0.0
    #: a conditional path point (OpenSim ConditionalPathPoint): in the path only while
    #: the joint's angle is inside the range
    active: ActiveRange | None = None
    #: a moving path point (OpenSim MovingPathPoint): (ξ, η) functions of a joint's angle
    #: (``at`` is then its place at θ = 0)
    moving: PointMotion | None = None


@dataclass(frozen=True)
class ActiveRange:
    """The joint angle range [rad] (``lo`` ≤ θ ≤ ``hi``, as OpenSim's) over which a
    conditional path point is in its path."""

    joint: str
    lo: float
    hi: float


@dataclass(frozen=True)
class PointMotion:
    """A body point whose local coordinates are functions of joint ``joint``'s angle θ:
    (ξ(θ), η(θ)) [m] (OpenSim MovingPathPoint, its x, y locations as (η, −ξ))."""

    joint: str
    xi: AngleFunction
    eta: AngleFunction

    def at(self, theta: Any) -> tuple:
        return (self.xi.value(theta), self.eta.value(theta))


@dataclass(frozen=True)
class JointLocation:
    """A hinge whose centre moves on its parent with the joint's own angle θ: its place
    (ξ(θ), η(θ)) [m] in the parent's frame (OpenSim CustomJoint with translations that are
    functions of its rotation: the knee of the gait models)."""

    xi: AngleFunction
    eta: AngleFunction

    def at(self, theta: Any) -> tuple:
        return (self.xi.value(theta), self.eta.value(theta))

    def rate(self, theta: Any) -> tuple:
        """(dξ/dθ, dη/dθ)."""
        return (self.xi.slope(theta), self.eta.slope(theta))


@dataclass(frozen=True)
class Segment:
    """A rigid segment: ``mass`` [kg], ``length`` [m] (proximal to distal joint),
    centre of mass ``com = (ξ_C, η_C)`` [m] and moment of inertia ``inertia`` about the
    centre of mass [kg m²] (seed 004, Table 2)."""

    name: str
    mass: float
    length: float
    com: Vec2
    inertia: float


@dataclass(frozen=True)
class Support:
    """The base body S0: ``fixed`` at ``position``, or following a ``prescribed`` motion
    r_Sd(t) of its origin (rheonomic; the trajectory comes with the motion data and
    ``position`` is its nominal value). The support translates but never rotates.

    ``coordinates`` names the motion-file columns of a prescribed support's x and y (a
    floating base read from its recorded motion: OpenSim's ``pelvis_tx``, ``pelvis_ty``);
    default ``<name>_x``, ``<name>_y``. Inverse dynamics reports the force the support
    exerts on the bodies as those coordinates' generalized forces (OpenSim's residuals)."""

    name: str
    motion: Literal["fixed", "prescribed"]
    position: Vec2 = (0.0, 0.0)
    coordinates: tuple[str, str] | None = None

    @property
    def columns(self) -> tuple[str, str]:
        """The motion-file columns of the support's x and y."""
        return self.coordinates or (f"{self.name}_x", f"{self.name}_y")


@dataclass(frozen=True)
class Coordinate:
    """A name a joint's angle goes by in motion files (an OpenSim coordinate, say), with
    the map to symbio's angle: θ = ``sign`` · θ_file + ``offset`` [rad] (OpenSim's ankle
    angle is 0 where symbio's is 90°: offset π/2)."""

    name: str
    sign: float = 1.0
    offset: float = 0.0

    def to_theta(self, values):
        """θ [rad] from the file's values [rad]."""
        return self.sign * values + self.offset


@dataclass(frozen=True)
class Joint:
    """An ideal hinge between ``parent`` (a segment or the support) and ``child``
    (a segment). ``at`` locates the hinge in the parent's frame; on a segment it defaults
    to the distal end (length, 0), on the support to its origin (0, 0). ``range`` is the
    physiological range of the relative angle θ [rad] (where moment-arm polynomials
    hold; used for sampling, fitting and checks), default (−π, π)."""

    name: str
    parent: str
    child: str
    at: Vec2
    range: Vec2 = (-math.pi, math.pi)
    #: the names the angle goes by in motion files (``coordinates`` in the model file)
    coordinates: tuple[Coordinate, ...] = ()
    #: a centre that moves with the angle (``at`` is then its place at θ = 0)
    location: JointLocation | None = None


@dataclass(frozen=True)
class Muscle:
    """A massless cable actuator with physiological cross-sectional area ``pcsa`` [m²];
    its control is the stress σ [Pa], its force F = A σ, bounded by
    ``stress_min`` ≤ σ ≤ ``stress_max``. ``physiology``, when the model file gives it, makes
    it a Hill-type unit for the physiological solves (:class:`symbio.model.hill.HillUnit`)."""

    name: str
    pcsa: float
    path: PathBase
    stress_min: float
    stress_max: float
    full_name: str = ""
    physiology: HillUnit | None = None

    @property
    def force_min(self) -> float:
        return self.pcsa * self.stress_min

    @property
    def force_max(self) -> float:
        return self.pcsa * self.stress_max


@dataclass(frozen=True)
class PointMass:
    """A point mass [kg] fixed on a segment at ``at`` (local coordinates, m)."""

    body: str
    mass: float
    at: Vec2


@dataclass(frozen=True)
class Load:
    """A constant external force ``force`` = (Fx, Fy) [N] in the global frame, applied at
    point ``at`` of segment ``body``."""

    body: str
    at: Vec2
    force: Vec2


@dataclass(frozen=True)
class ExternalLoad:
    """A time-varying external load on segment ``body`` (``[external_loads.NAME]``): a
    force (F_x, F_y) [N] at a point (P_x, P_y) [m] and a free moment M_z [N m], all in the
    global frame, given per frame with the motion (a ground reaction, say: OpenSim's
    ExternalForce expressed in ground). They enter every formulation's equations as
    known inputs of the kernels (after the support inputs in ``s``)."""

    name: str
    body: str
    description: str = ""
    #: the body an OpenSim ExternalLoads file names for it, when that body was lumped into
    #: ``body`` (a welded foot bone: calcn_r into talus_r)
    applied_to: str = ""


@dataclass(frozen=True)
class Marker:
    """A named motion-capture marker fixed on a body (seed 004 §4: S, E, W)."""

    name: str
    body: str
    at: Vec2


@dataclass(frozen=True)
class Task:
    """A synthetic task declared in the model file (``[tasks.NAME]``): each listed joint's
    angle θ [rad] at the start and end, and at the middle (``angles``: joint → (start,
    peak)); the other joints move generically inside their ranges. ``duration`` [s],
    ``frames`` samples (np.linspace), nominal camera ``rate`` [Hz]; ``description`` says
    what the task is and why it is there."""

    name: str
    angles: dict[str, tuple[float, float]] = field(default_factory=dict, compare=False)
    description: str = ""
    duration: float = 1.79
    frames: int = 90
    rate: float = 50.0


@dataclass(frozen=True)
class Model:
    """A planar musculoskeletal tree: a support, segments connected by hinge joints, and
    muscles. Segments are stored in topological order (every parent before its children);
    that order defines the order of the coordinates in every later stage."""

    name: str
    support: Support
    segments: tuple[Segment, ...]
    joints: tuple[Joint, ...]
    muscles: tuple[Muscle, ...]
    gravity: float = 9.81
    point_masses: tuple[PointMass, ...] = ()
    loads: tuple[Load, ...] = ()
    reference_posture: dict[str, float] = field(default_factory=dict, compare=False)
    #: the synthetic tasks of the model file, the first one the default
    tasks: tuple[Task, ...] = field(default=(), compare=False)
    title: str = ""
    stress_min: float = 0.0
    stress_max: float = math.inf
    markers: tuple[Marker, ...] = ()
    #: time-varying loads whose values come with the motion (kernel inputs)
    external_loads: tuple[ExternalLoad, ...] = ()
    source: str | None = field(default=None, compare=False)
    assumptions: tuple[str, ...] = field(default=(), compare=False)

    # -- look-ups -------------------------------------------------------------------------
    @property
    def synthetic_task(self) -> dict[str, tuple[float, float]]:
        """joint → (start, peak) θ [rad] of the default (first) task; {} without tasks."""
        return dict(self.tasks[0].angles) if self.tasks else {}

    def task(self, name: str) -> Task:
        for t in self.tasks:
            if t.name == name:
                return t
        raise KeyError(name)

    def segment(self, name: str) -> Segment:
        for s in self.segments:
            if s.name == name:
                return s
        raise KeyError(name)

    def joint(self, name: str) -> Joint:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)

    def muscle(self, name: str) -> Muscle:
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(name)

    @property
    def body_names(self) -> tuple[str, ...]:
        return (self.support.name, *(s.name for s in self.segments))

    @property
    def dof(self) -> int:
        """Degrees of freedom: one rotation per segment (the support is driven)."""
        return len(self.segments)

    def parent_joint(self, segment: str) -> Joint:
        """The joint whose child is ``segment``."""
        for j in self.joints:
            if j.child == segment:
                return j
        raise KeyError(segment)

    def ancestors(self, body: str) -> list[str]:
        """Bodies from ``body`` up to the support, ``body`` first."""
        chain = [body]
        while chain[-1] != self.support.name:
            chain.append(self.parent_joint(chain[-1]).parent)
        return chain

    def joints_between(self, body_a: str, body_b: str) -> list[str]:
        """Names of the joints on the tree path between two bodies, ordered from the
        body nearer the support outwards."""
        up_a, up_b = self.ancestors(body_a), self.ancestors(body_b)
        common = next(b for b in up_a if b in up_b)
        path_a = [self.parent_joint(b).name for b in up_a[: up_a.index(common)]]
        path_b = [self.parent_joint(b).name for b in up_b[: up_b.index(common)]]
        return list(reversed(path_a)) + list(reversed(path_b))

    def walk(self, body_a: str, body_b: str) -> list[tuple[str, bool]]:
        """Joints crossed walking along the tree from ``body_a`` to ``body_b``, in walking
        order, each with ``outward`` = True when crossed from parent to child."""
        up_a, up_b = self.ancestors(body_a), self.ancestors(body_b)
        common = next(b for b in up_a if b in up_b)
        inward = [(self.parent_joint(x).name, False) for x in up_a[: up_a.index(common)]]
        outward = [
            (self.parent_joint(x).name, True) for x in reversed(up_b[: up_b.index(common)])
        ]
        return inward + outward

    def crossed_joints(self, muscle: str | Muscle) -> list[str]:
        """Joints a muscle spans (for a points path, the union over its straight pieces)."""
        m = self.muscle(muscle) if isinstance(muscle, str) else muscle
        return m.path.crossed_joints(self)

    def iter_bodies_points(self) -> Iterator[Point]:
        """Every point the model fixes on a body (muscle points, masses, loads)."""
        for m in self.muscles:
            yield from m.path.body_points()
        for pm in self.point_masses:
            yield Point(pm.body, pm.at)
        for ld in self.loads:
            yield Point(ld.body, ld.at)
