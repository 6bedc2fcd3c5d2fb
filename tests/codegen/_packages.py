"""Compile models into temporary generated packages and import them by path."""

from __future__ import annotations

import importlib.util
import sys
import uuid
from pathlib import Path

from symbio.codegen import compile_model


def import_package(path: Path):
    """Import a generated package directory under a unique module name."""
    name = f"gen_{path.name}_{uuid.uuid4().hex[:8]}"
    spec = importlib.util.spec_from_file_location(
        name, path / "__init__.py", submodule_search_locations=[str(path)]
    )
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def compiled(model, out: Path, **kw):
    report = compile_model(model, out, **kw)
    return report, import_package(out)
