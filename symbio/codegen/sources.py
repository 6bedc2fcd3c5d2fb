"""The model files a kernel package was generated from, as its manifest records them
(without loading the code generator: ``symbio compile`` compares them to decide whether a
package is up to date)."""

from __future__ import annotations

import hashlib
import os
import tomllib
from pathlib import Path

from symbio.model import Model


def source_files(model: Model, out_dir: Path) -> dict[str, str]:
    """sha256 of the model file (and its variant bases), by path relative to out_dir."""
    files: dict[str, str] = {}
    if not model.source:
        return files
    todo = [Path(model.source)]
    while todo:
        path = todo.pop()
        if not path.exists():
            continue
        data = path.read_bytes()
        rel = os.path.relpath(path.resolve(), out_dir.resolve())
        files[Path(rel).as_posix()] = hashlib.sha256(data).hexdigest()
        try:
            base = tomllib.loads(data.decode("utf-8")).get("base")
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            base = None
        if isinstance(base, str):
            todo.append(path.parent / base)
    return dict(sorted(files.items()))
