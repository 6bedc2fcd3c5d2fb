"""Numeric geometry at one posture (relative joint angles θ, by joint name): positions,
muscle path lengths and moment arms — for ``symbio check``, model checks and tests. The
same path code as the derivation (:mod:`symbio.model.paths`), evaluated with numbers.

>>> from symbio.model import load_model
>>> m = load_model("upper_limb")
>>> round(moment_arm(m, {"S": 0.0, "E": 1.5707963}, m.muscle("m4"), "E") * 1e3, 2)
46.87
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from symbio.geometry.constants import ModelConstants, numeric_leaf
from symbio.geometry.frames import frames_from_relative_angles
from symbio.model import Model, Muscle, Point
from symbio.model.paths import PathBase, PathGeometry

__all__ = ["joint_position", "moment_arm", "path_geometry", "path_length", "path_lengths",
           "point_position"]


def point_position(
    model: Model, theta: Mapping[str, float], point: Point, support: Sequence | None = None
) -> np.ndarray:
    """Global position of a body-fixed point."""
    f = frames_from_relative_angles(model, theta, support)
    return np.array(f.point(point.body, point.at), float)


def joint_position(model: Model, theta: Mapping[str, float], joint: str) -> np.ndarray:
    """Global position of a joint centre."""
    return np.array(frames_from_relative_angles(model, theta).joint_centre(joint), float)


def path_geometry(
    model: Model, theta: Mapping[str, float], muscle: Muscle | str | PathBase
) -> PathGeometry:
    """Forces per unit tension, length and moment arms of a muscle's path (or of a path
    placed in ``model``) at ``theta``."""
    frames = frames_from_relative_angles(model, theta)
    if isinstance(muscle, PathBase):
        reference = frames_from_relative_angles(model, {})
        c = muscle.constants(model, "path", "path", numeric_leaf, reference)
        return muscle.geometry(model, frames, c)
    m = model.muscle(muscle) if isinstance(muscle, str) else muscle
    c = ModelConstants.numeric(model).muscles[m.name].path
    return m.path.geometry(model, frames, c)


def path_length(
    model: Model, theta: Mapping[str, float], muscle: Muscle | str | PathBase
) -> float:
    """Length of a muscle's path [m] at ``theta``."""
    return float(path_geometry(model, theta, muscle).length)


def path_lengths(model: Model, theta: Mapping[str, float]) -> np.ndarray:
    """Lengths [m] of every muscle's path at ``theta`` (model order): the frames and the
    model's constants built once for all of them."""
    frames = frames_from_relative_angles(model, theta)
    constants = ModelConstants.numeric(model).muscles
    return np.array([float(m.path.geometry(model, frames, constants[m.name].path).length)
                     for m in model.muscles], float)


def moment_arm(
    model: Model, theta: Mapping[str, float], muscle: Muscle | str | PathBase, joint: str
) -> float:
    """Signed moment arm −∂l/∂θ_joint [m] (positive for flexion) at ``theta``; 0 for a
    joint the muscle does not cross."""
    return float(path_geometry(model, theta, muscle).moment_arms.get(joint, 0.0))
