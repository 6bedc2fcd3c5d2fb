"""Compile models into temporary generated packages and import them by path."""

from __future__ import annotations

from pathlib import Path

from symbio.codegen import compile_model
from symbio.kernels import import_package as _import


def import_package(path: Path):
    """Import a generated package directory under a unique module name."""
    return _import(path, fresh=True)


def compiled(model, out: Path, **kw):
    report = compile_model(model, out, **kw)
    return report, import_package(out)
