"""Muscle path types, one module and one class each (see :mod:`.base`).

Every module of this package is imported here, so a new path type is one new module: its
class registers itself in :data:`PATH_TYPES` by its ``type``.

>>> sorted(PATH_TYPES)
['effective', 'points']
"""

from __future__ import annotations

import importlib
import pkgutil

from symbio.model.paths.base import (
    PATH_TYPES,
    AppliedForce,
    Kinematics,
    Leaf,
    PathBase,
    PathGeometry,
)

# the built-in types first, in the order messages list them ("expected one of 'points',
# 'effective', ..."), then any other module of the package, alphabetically
for _name in ("points", "effective", *(i.name for i in pkgutil.iter_modules(__path__))):
    if _name != "base":
        importlib.import_module(f"{__name__}.{_name}")

from symbio.model.paths.effective import (  # noqa: E402
    ConstantMomentArm,
    EffectivePath,
    JointCrossing,
    MomentArm,
    PolynomialMomentArm,
)
from symbio.model.paths.points import PointsPath  # noqa: E402

__all__ = [
    "PATH_TYPES",
    "AppliedForce",
    "ConstantMomentArm",
    "EffectivePath",
    "JointCrossing",
    "Kinematics",
    "Leaf",
    "MomentArm",
    "PathBase",
    "PathGeometry",
    "PointsPath",
    "PolynomialMomentArm",
]
