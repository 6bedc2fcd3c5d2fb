"""symbio: symbolic model generation and code emission for planar musculoskeletal models.

Pipeline (one direction): model files → derivation (SymPy) → emission (Jinja2) →
kernels → static optimization → studies.
"""

__version__ = "0.2.0"

from symbio.model import (  # noqa: E402
    Model,
    ModelError,
    content_hash,
    load_model,
    loads_model,
    replace_path,
    scale_model,
    set_parameter,
    split_muscle,
)

__all__ = [
    "Model",
    "ModelError",
    "__version__",
    "content_hash",
    "load_model",
    "loads_model",
    "replace_path",
    "scale_model",
    "set_parameter",
    "split_muscle",
]
