"""Model files: typed description, loading and validation, and study operations."""

from symbio.model.document import build_model, content_hash, model_to_document
from symbio.model.errors import ModelError
from symbio.model.load import load_model, loads_model
from symbio.model.operations import (
    rename,
    replace_path,
    scale_model,
    set_parameter,
    split_muscle,
)
from symbio.model.types import (
    ConstantMomentArm,
    EffectivePath,
    Joint,
    JointCrossing,
    Load,
    Marker,
    Model,
    Muscle,
    Point,
    PointMass,
    PointsPath,
    PolynomialMomentArm,
    Segment,
    Support,
)

__all__ = [
    "ConstantMomentArm",
    "EffectivePath",
    "Joint",
    "JointCrossing",
    "Load",
    "Marker",
    "Model",
    "ModelError",
    "Muscle",
    "Point",
    "PointMass",
    "PointsPath",
    "PolynomialMomentArm",
    "Segment",
    "Support",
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
