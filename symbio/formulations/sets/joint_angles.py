"""Joint angles: q = θ, θ_J = φ_child − φ_parent, one per segment's parent joint in model
order (robotics' joint coordinates; an equally valid minimal set, ../shared/DESIGN.md).
The equations come from the projective scheme (:mod:`..projective`).

>>> from symbio.model import load_model
>>> JointAngles(load_model("upper_limb")).coordinate_names()
['theta_S', 'theta_E']
"""

from __future__ import annotations

from typing import Any

from symbio.formulations.projective import ProjectiveFormulation

__all__ = ["JointAngles"]


class JointAngles(ProjectiveFormulation):
    """q = θ (relative joint angles), B̄ from the moment arms directly."""

    name = "joint_angles"
    aliases = ("relative",)
    title = "joint (relative) angles θ"
    order = 20
    absolute_angles = False

    def coordinate_names(self) -> list[str]:
        return [f"theta_{self.model.parent_joint(s.name).name}" for s in self.model.segments]

    def segment_angles(self, q: list) -> dict[str, Any]:
        sup = self.model.support.name
        phi: dict[str, Any] = {sup: 0}
        for i, seg in enumerate(self.model.segments):  # parents first
            phi[seg.name] = phi[self.model.parent_joint(seg.name).parent] + q[i]
        return phi

    def coordinates(self, trajectory):
        return trajectory.theta, trajectory.theta_d, trajectory.theta_dd
