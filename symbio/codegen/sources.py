"""What a kernel package was generated from, as its manifest records it — the model files
and the generator's fingerprint — without loading the code generator: ``symbio compile``
compares them to decide whether a package is up to date, the kernel cache keys on them."""

from __future__ import annotations

import functools
import hashlib
import os
import tomllib
from pathlib import Path

from symbio import __version__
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


#: the parts of symbio whose code decides what a kernel package holds (the model reader
#: and its paths and muscles, the geometry, the formulations, the code generator)
GENERATOR_PARTS = ("model", "geometry", "formulations", "codegen")


@functools.lru_cache(maxsize=1)
def generator_fingerprint() -> str:
    """symbio's version and a digest of the generator's own sources: a cached package is
    reused only by the code that made it (an edited checkout, or another build of the same
    version, compiles anew), and ``symbio compile`` finds a package up to date only when
    its manifest records this fingerprint. Read once per process (about 1 ms)."""
    return f"{__version__}+{sources_digest(Path(__file__).resolve().parent.parent)}"


def sources_digest(root: Path) -> str:
    """A digest of the ``.py`` and ``.j2`` files (paths and bytes) under ``root``'s
    :data:`GENERATOR_PARTS`."""
    h = hashlib.sha256()
    for part in GENERATOR_PARTS:
        for path in sorted((root / part).rglob("*")):
            if path.suffix in (".py", ".j2") and path.is_file():
                h.update(path.relative_to(root).as_posix().encode())
                h.update(path.read_bytes())
    return h.hexdigest()[:12]
