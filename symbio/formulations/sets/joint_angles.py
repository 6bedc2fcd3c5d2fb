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
from symbio.geometry.tree import absolute_angles

__all__ = ["JointAngles"]


class JointAngles(ProjectiveFormulation):
    """q = θ (relative joint angles), B̄ from the moment arms directly."""

    name = "joint_angles"
    aliases = ("relative",)
    title = "joint (relative) angles θ"
    order = 20

    def coordinate_names(self) -> list[str]:
        return [f"theta_{self.model.parent_joint(s.name).name}" for s in self.model.segments]

    def coordinate_keys(self) -> list[str]:
        return [f"joints.{self.model.parent_joint(s.name).name}" for s in self.model.segments]

    def segment_angles(self, q: list) -> dict[str, Any]:
        theta = {
            self.model.parent_joint(s.name).name: q[i] for i, s in enumerate(self.model.segments)
        }
        return absolute_angles(self.model, theta)

    def segment_rates(self, i, omega_parent, alpha_parent, qd, qdd, let):
        seg = self.model.segments[i].name
        return let(f"w_{seg}", omega_parent + qd[i]), let(f"al_{seg}", alpha_parent + qdd[i])

    def from_joint_angles(self, tau_theta: Any) -> Any:
        return tau_theta

    def coordinates(self, trajectory):
        return trajectory.theta, trajectory.theta_d, trajectory.theta_dd
