"""Compiling a kernel package on demand: the bridge from the runtime to the code generator,
which (with SymPy) is imported only when a package has to be built."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

from symbio.codegen.options import C_FLAGS
from symbio.model import Model

__all__ = ["C_FLAGS", "compile_package"]


def compile_package(
    model: Model,
    out: Path,
    coordinate_sets: Iterable[str],
    targets: Iterable[str],
    progress: Callable[[str], None] | None = None,
):
    """Derive, emit and (where a compiler exists) build the package of ``model`` in
    ``out`` for the cache (no source-file record: the entry is keyed on the model's
    content); returns the compile report."""
    from symbio.codegen.emit import compile_model

    return compile_model(
        model, out, coordinate_sets, targets, progress=progress, record_sources=False
    )
