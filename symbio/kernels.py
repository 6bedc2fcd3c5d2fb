"""Kernels for a loaded model: reuse a generated package whose manifest matches the
model, or compile one into a cache directory.

>>> from symbio.model import load_model
>>> k = kernels_for_model(load_model("models/upper_limb.toml"), coords=("joint",))
>>> k.backend in ("c", "numpy")
True
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType

from symbio.codegen import compile_model
from symbio.codegen.emit import identifier
from symbio.model import Model, content_hash

REPO_GENERATED = Path(__file__).resolve().parents[1] / "generated"


def cache_dir() -> Path:
    """Where compiled kernel packages are cached (``$SYMBIO_CACHE`` or ~/.cache/symbio)."""
    env = os.environ.get("SYMBIO_CACHE")
    if env:
        return Path(env)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "symbio"


def _matches(pkg: Path, model: Model, coords: Iterable[str]) -> bool:
    try:
        manifest = json.loads((pkg / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    have = {c["name"] for c in manifest.get("coordinate_sets", [])}
    from symbio import __version__

    return (
        manifest.get("model_hash") == content_hash(model)
        and manifest.get("generator") == f"symbio {__version__}"
        and set(coords) <= have
        and not manifest.get("baked_parameters", False)
    )


def import_package(path: Path, fresh: bool = False) -> ModuleType:
    """Import a generated package from its directory (``fresh``: under a new module name,
    running its import-time checks again)."""
    name = f"symbio_kernels_{path.name}_{content_hash_short(path)}"
    if fresh:
        name += f"_{uuid.uuid4().hex[:8]}"
    elif name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(
        name, path / "__init__.py", submodule_search_locations=[str(path)]
    )
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def content_hash_short(path: Path) -> str:
    try:
        return json.loads((path / "manifest.json").read_text())["model_hash"][:12]
    except (OSError, ValueError, KeyError):
        return "unknown"


def kernel_package(
    model: Model,
    coords: Iterable[str] = ("joint", "natural"),
    progress: Callable[[str], None] | None = None,
) -> ModuleType:
    """The generated package of ``model``: ``generated/<model>`` when it matches the model
    (content hash) and has the coordinate sets, else a cached compile."""
    coords = tuple(coords)
    ident = identifier(model.name)
    for candidate in (REPO_GENERATED / ident, cache_dir() / f"{ident}-{content_hash(model)[:16]}"):
        if _matches(candidate, model, coords):
            return import_package(candidate)
    out = cache_dir() / f"{ident}-{content_hash(model)[:16]}"
    if progress:
        progress(f"compiling kernels of '{model.name}' into {out}")
    compile_model(model, out, coords=coords, targets=("c", "python"), progress=progress)
    return import_package(out)


def kernels_for_model(
    model: Model,
    coords: Iterable[str] = ("joint", "natural"),
    backend: str = "auto",
    progress: Callable[[str], None] | None = None,
):
    """Loaded kernels (C when a compiler is available, else NumPy) for ``model``."""
    return kernel_package(model, coords, progress).load(backend)
