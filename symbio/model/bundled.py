"""The models that ship with symbio (package data under ``symbio/models/``), by name.

A model file argument that names no existing file but a bundled model — ``upper_limb``,
``upper_limb.toml`` — loads the bundled one, so the examples work from an installed wheel
in any directory:

>>> "upper_limb" in bundled_models(), "upper_limb_m4split" in bundled_models()
(True, True)
>>> resolve_model_file("upper_limb").name
'upper_limb.toml'
"""

from __future__ import annotations

import os
from pathlib import Path


def models_dir() -> Path:
    """The folder of the bundled model files (package data beside the package's modules:
    symbio is installed as files, never zipped, so no ``importlib.resources`` is needed,
    which would cost ``symbio solve`` its import)."""
    return Path(__file__).resolve().parent.parent / "models"


def bundled_models() -> list[str]:
    """Names (file stems) of the bundled models."""
    return sorted(p.stem for p in models_dir().glob("*.toml"))


def bundled_path(name: str | os.PathLike) -> Path | None:
    """The bundled model file called ``name`` (with or without ``.toml``), or None."""
    text = os.fspath(name)
    if os.sep in text or (os.altsep and os.altsep in text):
        return None
    stem = text[:-5] if text.endswith(".toml") else text
    path = models_dir() / f"{stem}.toml"
    return path if stem in bundled_models() else None


def resolve_model_file(name: str | os.PathLike) -> Path:
    """``name`` as a path when it exists (or names a folder), else the bundled model of that
    name, else ``name`` unchanged (loading it then reports "no such file")."""
    path = Path(name)
    if path.exists():
        return path
    if path.parent.name == "models" and bundled_path(path.name):  # the checkout's old place
        return bundled_path(path.name) or path
    return bundled_path(name) or path
