"""Body frames of a model's configuration, over any :class:`~symbio.geometry.algebra.Algebra`.

Every coordinate set describes the configuration through the same two quantities per body:
the position of its frame origin (its proximal joint) and the unit vector u of its ξ axis.
From those, one machinery serves all sets and all scalar types: positions of body points
(seed 004, eq. 3), joint centres and relative joint angles — what the muscle paths need
(:class:`symbio.model.paths.Kinematics`).

>>> from symbio.model import load_model
>>> m = load_model("upper_limb")
>>> f = frames_from_relative_angles(m, {"S": 0.0, "E": 0.0})
>>> [round(float(v), 3) for v in f.point("S2", (0.295, 0.0))]
[0.0, -0.606]
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from symbio.geometry.algebra import NUMERIC, Algebra
from symbio.geometry.tree import absolute_angles
from symbio.model import Model
from symbio.model.types import JointLocation

__all__ = [
    "BodyFrame",
    "Frames",
    "UnitVectorFrames",
    "frames_from_angles",
    "frames_from_relative_angles",
]


@dataclass
class BodyFrame:
    """Origin (proximal joint) and unit ξ axis ``u`` of a body, and its absolute angle φ.

    The support has u = (0, −1) (φ = 0) but its points are given as global offsets (x, y)
    from its origin (``global_offsets``), as in model files.
    """

    origin: tuple
    u: tuple
    angle: Any
    alg: Algebra
    global_offsets: bool = False

    def point(self, at: Sequence) -> tuple:
        """Global position of the local point ``at`` = (ξ, η) — seed 004, eq. (3)."""
        if self.global_offsets:
            return self.alg.add(self.origin, at)
        return self.alg.add(self.origin, self.alg.local(self.u, at))

    def local(self, r: Sequence) -> tuple:
        """Local coordinates (ξ, η) of the global point ``r`` in this frame."""
        d = self.alg.sub(r, self.origin)
        if self.global_offsets:
            return tuple(d)
        return (self.alg.dot(d, self.u), self.alg.dot(d, self.alg.perp(self.u)))


class Frames:
    """The frames of all bodies of ``model`` in one configuration.

    ``joint_at`` gives each joint's location on its parent (numbers or symbols); the
    support is in ``fixed`` (its frame does not depend on the coordinates).
    """

    def __init__(
        self,
        model: Model,
        bodies: dict[str, BodyFrame],
        joint_at: Mapping[str, Sequence],
        alg: Algebra,
    ) -> None:
        self.model = model
        self.bodies = bodies
        self.joint_at = dict(joint_at)
        self.alg = alg
        self.fixed = {model.support.name}

    def __getitem__(self, body: str) -> BodyFrame:
        return self.bodies[body]

    def point(self, body: str, at: Sequence) -> tuple:
        """Global position of the point ``at`` of ``body``."""
        return self.bodies[body].point(at)

    def vector(self, body: str, local: Sequence) -> tuple:
        """The global components of a vector given in ``body``'s local (ξ, η) axes."""
        b = self.bodies[body]
        return tuple(local) if b.global_offsets else self.alg.local(b.u, local)

    def joint_location(self, joint: str) -> tuple:
        """The joint's place (ξ, η) on its parent: fixed, or a function of its angle (a
        moving centre, :class:`~symbio.model.types.JointLocation`)."""
        at = self.joint_at[joint]
        if isinstance(at, JointLocation):
            return at.at(self.relative_angle(joint))
        return at

    def joint_centre(self, joint: str) -> tuple:
        """Global position of a joint centre (on its parent)."""
        j = self.model.joint(joint)
        return self.bodies[j.parent].point(self.joint_location(joint))

    def joint_centre_rate(self, joint: str) -> tuple | None:
        """∂c_J/∂θ_J (global) of a moving joint centre; None for a fixed one."""
        at = self.joint_at[joint]
        if not isinstance(at, JointLocation):
            return None
        parent = self.bodies[self.model.joint(joint).parent]
        rate = at.rate(self.relative_angle(joint))
        return tuple(rate) if parent.global_offsets else self.alg.local(parent.u, rate)

    def point_rate(self, body: str, at: Sequence, joint: str) -> tuple:
        """∂r/∂θ_J (global) of the point ``at`` of ``body`` when the angle of joint ``joint``
        turns everything distal to it about its centre (and moves the centre, if it moves):
        ẑ × (r − c_J) + ∂c_J/∂θ_J; (0, 0) for a point that is not distal to the joint."""
        j = self.model.joint(joint)
        if j.child not in self.model.ancestors(body):
            return (0, 0)
        r = self.point(body, at)
        v = self.alg.perp(self.alg.sub(r, self.joint_centre(joint)))
        shift = self.joint_centre_rate(joint)
        return v if shift is None else self.alg.add(v, shift)

    def relative_angle(self, joint: str) -> Any:
        """θ_J = φ_child − φ_parent."""
        j = self.model.joint(joint)
        return self.bodies[j.child].angle - self.bodies[j.parent].angle


class UnitVectorFrames(Frames):
    """Frames whose bodies are given by their axes (natural coordinates): the relative
    angle is the angle between the axes, atan2(u_p × u_c, u_p · u_c)."""

    def relative_angle(self, joint: str) -> Any:
        j = self.model.joint(joint)
        return self.alg.angle_between(self.bodies[j.parent].u, self.bodies[j.child].u)


def support_frame(origin: Sequence, alg: Algebra) -> BodyFrame:
    """The support's frame: translating with ``origin``, never rotating."""
    return BodyFrame(tuple(origin), (0, -1), 0, alg, global_offsets=True)


def frames_from_angles(
    model: Model,
    phi: Mapping[str, Any],
    support_origin: Sequence,
    joint_at: Mapping[str, Sequence] | None = None,
    alg: Algebra = NUMERIC,
) -> Frames:
    """Frames from the absolute angle φ of every segment (the support's origin at
    ``support_origin``; ``joint_at`` default: the model's joint locations)."""
    joint_at = joint_at if joint_at is not None else {
        j.name: j.location or j.at for j in model.joints
    }
    sup = model.support.name
    bodies = {sup: support_frame(support_origin, alg)}
    for seg in model.segments:  # topological order: the parent is already placed
        j = model.parent_joint(seg.name)
        at = joint_at[j.name]
        if isinstance(at, JointLocation):  # a moving centre: at its angle θ = φ_c − φ_p
            at = at.at(phi[seg.name] - bodies[j.parent].angle)
        origin = bodies[j.parent].point(at)
        bodies[seg.name] = BodyFrame(origin, alg.axis(phi[seg.name]), phi[seg.name], alg)
    return Frames(model, bodies, joint_at, alg)


def frames_from_relative_angles(
    model: Model,
    theta: Mapping[str, Any],
    support_origin: Sequence | None = None,
    alg: Algebra = NUMERIC,
) -> Frames:
    """Frames from relative joint angles θ (by joint name; missing joints at 0), the
    support at ``support_origin`` (default: its position)."""
    phi = absolute_angles(model, theta)
    origin = support_origin if support_origin is not None else model.support.position
    return frames_from_angles(model, phi, origin, alg=alg)
