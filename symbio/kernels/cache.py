"""This user's cache of compiled kernel packages.

An entry is one generated package (``<model>-<key>/``) whose key covers everything that
shapes it: the model's content hash, the coordinate sets, the targets, the C compiler and
its flags, and symbio's version. An entry is complete or absent: it is built in a
temporary sibling folder and renamed into place once its files and C library are written.

The cache lives in ``$SYMBIO_CACHE``, else ``$XDG_CACHE_HOME/symbio``, else
``~/.cache/symbio``, created with mode 0700 (``symbio cache list|clean``).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

__all__ = ["CacheEntry", "CacheError", "CacheKey", "cache_root", "clean", "entries"]


class CacheError(OSError):
    """The cache folder cannot be used (another user's, writable by others, not a folder)."""


def cache_root() -> Path:
    """The cache folder, created (mode 0700) if needed and checked to be this user's."""
    env = os.environ.get("SYMBIO_CACHE")
    if env:
        root = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        root = Path(xdg) / "symbio"
    try:
        root.mkdir(parents=True, exist_ok=True, mode=0o700)
        st = root.stat()
    except OSError as exc:
        raise CacheError(f"cannot use the kernel cache {root}: {exc}") from None
    if not root.is_dir() or st.st_uid != os.getuid() or st.st_mode & 0o022:
        raise CacheError(
            f"the kernel cache {root} belongs to another user or is writable by others; "
            "set SYMBIO_CACHE to a folder of your own"
        )
    return root


def kernels_root() -> Path:
    """The folder of the cached kernel packages."""
    path = cache_root() / "kernels"
    path.mkdir(exist_ok=True, mode=0o700)
    return path


@lru_cache(maxsize=4)
def compiler_id(cc: str | None = None) -> str:
    """The C compiler the kernels build with (``$CC``, cc, gcc or clang) and its version
    line, or ``"none"``."""
    for name in (cc, os.environ.get("CC"), "cc", "gcc", "clang"):
        path = name and shutil.which(name)
        if path:
            try:
                done = subprocess.run(
                    [path, "--version"], capture_output=True, text=True, timeout=30
                )
                version = (done.stdout.splitlines() or [""])[0].strip()
            except (OSError, subprocess.SubprocessError):
                version = "?"
            return f"{os.path.realpath(path)} {version}"
    return "none"


@dataclass(frozen=True)
class CacheKey:
    """What makes two compiled kernel packages interchangeable."""

    model_hash: str
    coordinate_sets: tuple[str, ...]
    targets: tuple[str, ...]
    compiler: str
    flags: tuple[str, ...]
    version: str

    @property
    def digest(self) -> str:
        blob = json.dumps(
            [
                self.model_hash,
                list(self.coordinate_sets),
                list(self.targets),
                self.compiler,
                list(self.flags),
                self.version,
            ]
        )
        return hashlib.sha256(blob.encode()).hexdigest()[:20]

    def to_json(self) -> dict:
        return {
            "model_hash": self.model_hash,
            "coordinate_sets": list(self.coordinate_sets),
            "targets": list(self.targets),
            "compiler": self.compiler,
            "flags": list(self.flags),
            "version": self.version,
        }


KEY_FILE = "cache_key.json"


@dataclass(frozen=True)
class CacheEntry:
    """One cached package: its folder, key, model name and size on disk."""

    path: Path
    key: CacheKey | None
    model: str
    size: int
    modified: float

    def describe(self) -> str:
        sets = ",".join(self.key.coordinate_sets) if self.key else "?"
        when = time.strftime("%Y-%m-%d %H:%M", time.localtime(self.modified))
        return f"{self.path.name:<40} {self.model:<20} {sets:<36} {self.size / 1e6:7.2f} MB  {when}"


def _size(path: Path) -> int:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())


def read_key(path: Path) -> CacheKey | None:
    try:
        d = json.loads((path / KEY_FILE).read_text(encoding="utf-8"))
        return CacheKey(
            d["model_hash"],
            tuple(d["coordinate_sets"]),
            tuple(d["targets"]),
            d["compiler"],
            tuple(d["flags"]),
            d["version"],
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None


def entries() -> list[CacheEntry]:
    """The complete entries of the cache (temporary folders of unfinished builds are not
    listed), oldest first."""
    out = []
    for path in sorted(kernels_root().iterdir()):
        if path.name.startswith(".") or not path.is_dir():
            continue
        try:
            model = json.loads((path / "manifest.json").read_text(encoding="utf-8"))["model"]
        except (OSError, ValueError, KeyError):
            model = "?"
        out.append(CacheEntry(path, read_key(path), model, _size(path), path.stat().st_mtime))
    return sorted(out, key=lambda e: e.modified)


#: a build folder left this long is taken for the leftover of an interrupted build
STALE_BUILD_SECONDS = 3600.0


def clean(model: str | None = None) -> tuple[int, int]:
    """Remove the cached packages (of ``model`` only, if given) and the leftovers of
    interrupted builds (temporary folders older than :data:`STALE_BUILD_SECONDS`: a build
    in progress is left alone); returns (entries removed, bytes freed)."""
    root = kernels_root()
    n = freed = 0
    now = time.time()
    for path in list(root.iterdir()):
        leftover = path.name.startswith(".")
        name = path.name.lstrip(".").split(".build-")[0]
        if model is not None and name.rsplit("-", 1)[0] != model:
            continue
        if leftover:
            if now - path.stat().st_mtime < STALE_BUILD_SECONDS:
                continue
        else:
            n += 1
        freed += _size(path) if path.is_dir() else path.stat().st_size
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    if model is None:
        libs = cache_root() / "libs"
        if libs.exists():
            freed += _size(libs)
            shutil.rmtree(libs, ignore_errors=True)
    return n, freed
