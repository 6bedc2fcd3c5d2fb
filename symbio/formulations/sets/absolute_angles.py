"""Absolute angles: q = φ, the deviation of each segment from the vertical downward
direction (seed 004 §3.1 — the paper's "joint coordinates"), one per segment in model
order. The equations come from the projective scheme (:mod:`..projective`).

>>> from symbio.model import load_model
>>> eq = AbsoluteAngles(load_model("upper_limb")).derive()
>>> eq.coordinate_names, eq.mass_matrix.shape, eq.B.shape
(['phi_S1', 'phi_S2'], (2, 2), (2, 8))
"""

from __future__ import annotations

from typing import Any

from symbio.formulations._sympy import sp
from symbio.formulations.projective import ProjectiveFormulation
from symbio.geometry.tree import relative_matrix

__all__ = ["AbsoluteAngles"]


class AbsoluteAngles(ProjectiveFormulation):
    """q = φ (absolute segment angles), B̄ = Tᵀ B̄_θ."""

    name = "absolute_angles"
    aliases = ("joint",)
    title = "absolute angles φ (the paper's joint coordinates, seed 004 §3.1)"
    order = 10

    def coordinate_names(self) -> list[str]:
        return [f"phi_{s.name}" for s in self.model.segments]

    def coordinate_keys(self) -> list[str]:
        return [f"segments.{s.name}" for s in self.model.segments]

    def segment_angles(self, q: list) -> dict[str, Any]:
        phi: dict[str, Any] = {self.model.support.name: 0}
        phi.update({s.name: q[i] for i, s in enumerate(self.model.segments)})
        return phi

    def segment_rates(self, i, omega_parent, alpha_parent, qd, qdd, let):
        return qd[i], qdd[i]

    def from_joint_angles(self, tau_theta: Any) -> Any:
        return sp.Matrix(relative_matrix(self.model)).T * tau_theta

    def coordinates(self, trajectory):
        return trajectory.phi, trajectory.phi_d, trajectory.phi_dd
