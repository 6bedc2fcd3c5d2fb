"""C libraries of symbio's own sources (not of a model), built on demand into this user's
cache and loaded only when this user built them from these sources.

A library is named after the sha256 of its source, the flags and the compiler
(``libs/<stem>-<digest>/lib<stem>-<digest>.so`` under :func:`~symbio.kernels.cache.cache_root`),
and carries a record of its own sha256 next to it: it is loaded when it belongs to this user
and its bytes match the record, else compiled again — into a temporary sibling, renamed into
place — as the generated kernel packages' libraries are.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import uuid
from collections.abc import Sequence
from pathlib import Path

from symbio.codegen.options import C_FLAGS
from symbio.kernels.cache import cache_root

__all__ = ["NativeBuildError", "build_library", "load_library"]


class NativeBuildError(RuntimeError):
    """No C compiler, the compilation failed, or the cache cannot hold the library."""


def _compiler() -> str:
    for cc in (os.environ.get("CC"), "cc", "gcc", "clang"):
        path = cc and shutil.which(cc)
        if path:
            return os.path.realpath(path)
    raise NativeBuildError("no C compiler found (set CC, or install gcc)")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _trusted(lib: Path) -> bool:
    """Built by this user: the library and its record are this user's, the record matches."""
    record = lib.with_name(lib.name + ".sha256")
    try:
        if lib.stat().st_uid != os.getuid() or record.stat().st_uid != os.getuid():
            return False
        return record.read_text(encoding="ascii").strip() == _sha256(lib)
    except (OSError, ValueError):
        return False


def build_library(source: Path, stem: str, flags: tuple[str, ...] = C_FLAGS,
                  includes: Sequence[Path] = ()) -> Path:
    """The shared library of the C file ``source`` (and the headers ``includes`` it
    includes, next to it): this user's build of exactly these bytes with these flags and
    compiler, compiled now if there is none. Raises :class:`NativeBuildError` when it
    cannot be built."""
    source = Path(source)
    cc = _compiler()
    code = b""
    for path in (source, *map(Path, includes)):
        try:
            code += path.name.encode() + b"\0" + path.read_bytes() + b"\0"
        except OSError as exc:
            raise NativeBuildError(f"cannot read {path}: {exc.strerror or exc}") from None
    blob = code + "\0".join((*flags, cc)).encode()
    digest = hashlib.sha256(blob).hexdigest()[:16]
    try:
        folder = cache_root() / "libs" / f"{stem}-{digest}"
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
    except OSError as exc:
        raise NativeBuildError(f"no cache folder for lib{stem}: {exc}") from None
    lib = folder / f"lib{stem}-{digest}.so"
    if lib.exists() and _trusted(lib):
        return lib
    tag = f"{os.getpid()}-{uuid.uuid4().hex[:12]}"
    tmp = folder / f".{lib.name}.{tag}.tmp"
    record = folder / f".{lib.name}.sha256.{tag}.tmp"
    try:
        cmd = [cc, *flags, "-shared", "-fPIC", "-o", str(tmp), str(source), "-lm"]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
        except (OSError, subprocess.SubprocessError) as exc:
            raise NativeBuildError(f"{' '.join(cmd)}: {exc}") from None
        if done.returncode != 0:
            raise NativeBuildError(f"{' '.join(cmd)} failed:\n{done.stderr[-2000:]}")
        record.write_text(_sha256(tmp) + "\n", encoding="ascii")
        os.replace(tmp, lib)
        os.replace(record, lib.with_name(lib.name + ".sha256"))
    except OSError as exc:
        raise NativeBuildError(f"cannot write lib{stem} into {folder}: {exc}") from None
    finally:
        for leftover in (tmp, record):
            try:
                leftover.unlink(missing_ok=True)
            except OSError:
                pass
    return lib


def load_library(source: Path, stem: str, flags: tuple[str, ...] = C_FLAGS,
                 includes: Sequence[Path] = ()) -> ctypes.CDLL:
    """:func:`build_library`, loaded (checked again just before it is loaded)."""
    lib = build_library(source, stem, flags, includes)
    if not _trusted(lib):
        raise NativeBuildError(f"{lib} changed while it was being loaded; not loaded")
    try:
        return ctypes.CDLL(str(lib))
    except OSError as exc:
        raise NativeBuildError(f"{lib}: cannot be loaded ({exc})") from None
