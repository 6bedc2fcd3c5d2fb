"""Structure of a model's tree that several stages share: the map between absolute and
relative angles (θ = T φ) and the basic points of the natural coordinates.

>>> from symbio.model import load_model
>>> m = load_model("upper_limb")
>>> relative_matrix(m)
[[1, 0], [-1, 1]]
>>> natural_layout(m).point_names
['S', 'S1_end', 'S2_end']
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from symbio.model import Model

__all__ = [
    "NaturalLayout",
    "absolute_angles",
    "absolute_from_relative",
    "natural_layout",
    "relative_angles",
    "relative_from_absolute",
    "relative_matrix",
]


def relative_matrix(model: Model) -> list[list[int]]:
    """T (n × n) with θ = T φ: θ_J = φ_child − φ_parent, rows and columns in segment order
    (row i: the parent joint of segment i)."""
    names = [s.name for s in model.segments]
    T = [[0] * len(names) for _ in names]
    for i, seg in enumerate(model.segments):
        T[i][i] = 1
        parent = model.parent_joint(seg.name).parent
        if parent in names:
            T[i][names.index(parent)] = -1
    return T


def absolute_angles(model: Model, theta: Mapping[str, Any]) -> dict[str, Any]:
    """φ of every body from the joint angles θ (by joint name; missing joints 0): φ_child =
    φ_parent + θ_J, φ_support = 0. Numbers, arrays or SymPy expressions alike."""
    phi: dict[str, Any] = {model.support.name: 0}
    for seg in model.segments:  # topological order: the parent is already known
        j = model.parent_joint(seg.name)
        phi[seg.name] = phi[j.parent] + theta.get(j.name, 0)
    return phi


def relative_angles(model: Model, phi: Mapping[str, Any]) -> dict[str, Any]:
    """θ of every joint from the absolute angles φ (by segment name): θ_J = φ_child − φ_parent."""
    return {
        j.name: phi[j.child] - (0 if j.parent == model.support.name else phi[j.parent])
        for j in model.joints
    }


def relative_from_absolute(model: Model, phi: np.ndarray) -> np.ndarray:
    """θ (K, n), one column per segment's parent joint, from φ (K, n) (segment order)."""
    by_joint = relative_angles(model, {s.name: phi[:, i] for i, s in enumerate(model.segments)})
    return np.column_stack([by_joint[model.parent_joint(s.name).name] for s in model.segments])


def absolute_from_relative(model: Model, theta: np.ndarray) -> np.ndarray:
    """φ (K, n) from θ (K, n) (columns in segment order, each its parent joint's θ)."""
    by_joint = {model.parent_joint(s.name).name: theta[:, i] for i, s in enumerate(model.segments)}
    phi = absolute_angles(model, by_joint)
    return np.column_stack([phi[s.name] for s in model.segments])


@dataclass
class NaturalLayout:
    """The basic points of the natural coordinates (seed 004 §3.2): per segment its
    proximal point P and distal end Q (indices into :attr:`points`). A child whose joint
    sits at its parent's distal end shares the parent's Q as its P (S, E, W for the upper
    limb); any other joint gets a separate point, tied to its parent by two linear
    constraints (``tied``)."""

    P: dict[str, int]
    Q: dict[str, int]
    points: list[tuple[str, str, tuple[float, float]]]  # (name, body, local point)
    tied: list[str]

    @property
    def point_names(self) -> list[str]:
        return [p[0] for p in self.points]

    def coordinate_names(self) -> list[str]:
        """x_<point>, y_<point> for every basic point, in order."""
        return [f"{c}_{p}" for p in self.point_names for c in ("x", "y")]


def natural_layout(model: Model) -> NaturalLayout:
    """The natural-coordinate layout of ``model`` (see :class:`NaturalLayout`)."""
    P: dict[str, int] = {}
    Q: dict[str, int] = {}
    points: list[tuple[str, str, tuple[float, float]]] = []
    tied: list[str] = []
    for seg in model.segments:
        j = model.parent_joint(seg.name)
        at_distal = j.location is None and j.parent != model.support.name and j.at == (
            model.segment(j.parent).length,
            0.0,
        )
        if at_distal:
            P[seg.name] = Q[j.parent]
        else:
            P[seg.name] = len(points)
            points.append((j.name, seg.name, (0.0, 0.0)))
            tied.append(j.name)
        Q[seg.name] = len(points)
        points.append((f"{seg.name}_end", seg.name, (seg.length, 0.0)))
    return NaturalLayout(P, Q, points, tied)
