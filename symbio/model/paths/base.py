"""The muscle path: one class per path type, in the spirit of ``PathwayBase`` in
``sympy.physics.mechanics``.

A muscle is a massless cable (../shared/DESIGN.md, "Muscles"). Its path type fixes, at
every configuration, the forces the cable puts on each body it touches and its length;
everything else follows from those — the generalized forces by virtual work, the moment
arms, the shortening velocity — in any coordinate set. A path class owns all of it:

- its data (frozen dataclass fields) and how a model file writes it (:meth:`parse`,
  :meth:`to_document`), with validation against the model;
- the joints it crosses, the body points it fixes, how it scales with a subject;
- its constants as parameters (:meth:`constants`: symbols in a derivation, numbers in a
  numeric check), with the key paths of the model document;
- its geometry (:meth:`geometry`): forces per unit tension, length and moment arms,
  written once against a :class:`Kinematics` — body frames as SymPy expressions of a
  coordinate set, or NumPy numbers at a posture.

Adding a path type means adding one module with one subclass here; it registers itself
by its ``type`` (the ``type = "..."`` of a model file's path table), and every stage
finds it through :data:`PATH_TYPES`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

if TYPE_CHECKING:
    from symbio.model.reader import Table
    from symbio.model.types import Model, Point

__all__ = [
    "PATH_TYPES",
    "AppliedForce",
    "Kinematics",
    "Leaf",
    "PathBase",
    "PathGeometry",
]

#: ``leaf(name, key, value, unit, description)`` makes one model constant: a SymPy symbol
#: during a derivation (registered as a kernel parameter), the value itself in a numeric
#: evaluation. ``name`` is the parameter's identifier, ``key`` its model-document key path.
Leaf = Callable[[str, str, float, str, str], Any]


class Algebra(Protocol):
    """Scalar functions and vector algebra of one scalar type (see :mod:`symbio.geometry`)."""

    pi: Any

    def sqrt(self, x: Any) -> Any: ...
    def sub(self, a: Sequence, b: Sequence) -> tuple: ...
    def add(self, a: Sequence, b: Sequence) -> tuple: ...
    def scale(self, k: Any, a: Sequence) -> tuple: ...
    def dot(self, a: Sequence, b: Sequence) -> Any: ...
    def perp(self, a: Sequence) -> tuple: ...
    def norm(self, a: Sequence) -> Any: ...


class Kinematics(Protocol):
    """What a path's geometry needs of a configuration: body points, joint centres and
    relative joint angles, with the vector algebra of their scalar type."""

    alg: Algebra

    def point(self, body: str, at: Sequence) -> tuple: ...
    def joint_centre(self, joint: str) -> tuple: ...
    def relative_angle(self, joint: str) -> Any: ...
    def point_rate(self, body: str, at: Sequence, joint: str) -> tuple: ...
    def vector(self, body: str, local: Sequence) -> tuple: ...


@dataclass
class AppliedForce:
    """Force ``force`` per unit tension (a vector) at the global point ``at`` of ``body``;
    ``local`` is that point's body-fixed local coordinates (ξ, η) where the path knows
    them (a path point), None where it does not (a tangent point on a wrapping surface)."""

    body: str
    at: tuple
    force: tuple
    #: a moving point's own motion on its body per unit angle of joint ``joint`` (∂r/∂θ,
    #: global): the force also does work along it, a generalized force on that angle
    along: tuple | None = None
    joint: str = ""
    local: tuple | None = None


@dataclass
class PathGeometry:
    """A muscle path in one configuration: its forces per unit tension on every body it
    touches (the support included; they sum to zero force and moment), its length and its
    signed moment arms −∂l/∂θ about the joints it crosses (+ flexor, − extensor)."""

    forces: list[AppliedForce]
    length: Any
    moment_arms: dict[str, Any]


#: path type name → path class (filled as the path modules are imported)
PATH_TYPES: dict[str, type[PathBase]] = {}


class PathBase(ABC):
    """Base class of the muscle path types (frozen dataclasses)."""

    #: the ``type`` of the path table in a model file
    type: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        name = cls.__dict__.get("type")
        if isinstance(name, str):
            PATH_TYPES[name] = cls

    #: the bodies of the path's first and last points (a field or a property of each type)
    origin_body: str
    insertion_body: str

    # -- data ----------------------------------------------------------------------------
    @abstractmethod
    def crossed_joints(self, model: Model) -> list[str]:
        """The joints the path spans, in model order."""

    @abstractmethod
    def body_points(self) -> tuple[Point, ...]:
        """Every point the path fixes on a body."""

    def as_path_points(self) -> tuple[Point, ...] | None:
        """The path as straight lines through body points (OpenSim PathPoints), or None
        when it is not one."""
        return None

    def sketch(self, kin: Kinematics, theta: dict[str, float]) -> dict[str, Any]:
        """What a drawing shows of this path at relative joint angles ``theta`` (numeric
        ``kin``): ``{"line": [points]}`` for a path through points, or ``{"origin": point,
        "circles": [(centre, radius)]}`` for a line of action given by its moment arms."""
        points = self.as_path_points()
        if points is None:
            raise NotImplementedError(f"{type(self).__name__} cannot be drawn")
        return {"line": [kin.point(p.body, p.at) for p in points]}

    def describe(self, joint: str) -> str:
        """A short note on how the path crosses ``joint`` (for ``symbio check``)."""
        return ""

    # -- model files ---------------------------------------------------------------------
    @classmethod
    @abstractmethod
    def parse(cls, table: Table, model: Model) -> PathBase:
        """The path of a model file's path table (its ``type`` already read), validated
        against ``model`` (bodies, joints, ranges); raises ModelError naming the key."""

    @abstractmethod
    def to_document(self) -> dict[str, Any]:
        """The path table in plain SI numbers; :meth:`parse` reads it back equal."""

    @abstractmethod
    def scaled(self, length_factor: Callable[[str], float], model: Model) -> PathBase:
        """The path on a subject whose body lengths are scaled by ``length_factor(body)``
        (seed 000's χ_L; a joint's moment arms scale with its child body)."""

    # -- constants and geometry ----------------------------------------------------------
    @abstractmethod
    def constants(self, model: Model, name: str, key: str, leaf: Leaf, reference: Kinematics):
        """The path's constants, each made by ``leaf`` with its parameter name (prefixed
        ``name``) and document key (under ``key``, the muscle's key path); ``reference``
        is the numeric configuration at θ = 0, for defaults derived from the geometry."""

    @abstractmethod
    def geometry(self, model: Model, kin: Kinematics, c: Any) -> PathGeometry:
        """Forces, length and moment arms in the configuration ``kin``, with the path's
        constants ``c`` (as :meth:`constants` made them)."""
