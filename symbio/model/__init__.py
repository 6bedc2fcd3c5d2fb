"""Model files (stage 1 of the pipeline): the typed, validated description of a model —
loading, validation, variants and study operations. Plain data in SI; nothing here knows
SymPy, templates or solvers."""

from symbio.model.errors import ModelError
from symbio.model.load import load_model, loads_model
from symbio.model.operations import (
    rename,
    replace_path,
    scale_model,
    set_parameter,
    split_muscle,
)
from symbio.model.parse import build_model
from symbio.model.paths import (
    PATH_TYPES,
    ConstantMomentArm,
    EffectivePath,
    JointCrossing,
    PathBase,
    PointsPath,
    PolynomialMomentArm,
)
from symbio.model.serialize import content_hash, model_to_document
from symbio.model.types import (
    Coordinate,
    ExternalLoad,
    Joint,
    Load,
    Marker,
    Model,
    Muscle,
    Point,
    PointMass,
    Segment,
    Support,
    Task,
)

__all__ = [
    "PATH_TYPES",
    "ConstantMomentArm",
    "EffectivePath",
    "Coordinate",
    "Joint",
    "JointCrossing",
    "ExternalLoad",
    "Load",
    "Marker",
    "Model",
    "ModelError",
    "Muscle",
    "PathBase",
    "Point",
    "PointMass",
    "PointsPath",
    "PolynomialMomentArm",
    "Segment",
    "Support",
    "Task",
    "build_model",
    "content_hash",
    "load_model",
    "loads_model",
    "model_to_document",
    "rename",
    "replace_path",
    "scale_model",
    "set_parameter",
    "split_muscle",
]
