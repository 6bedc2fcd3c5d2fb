"""Outputs written whole or not at all.

Every file and folder symbio writes goes first to a temporary sibling (same folder, so the
same file system) and is then renamed into place: after any interruption — Ctrl-C,
SIGKILL, a full disk — a reader sees the complete old or the complete new output, never a
mix (../shared/DESIGN.md, "Trust").

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text(d / "a.txt", "hello\\n")
>>> (d / "a.txt").read_text()
'hello\\n'
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import shutil
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = ["replacing_dir", "replacing_file", "write_bytes", "write_text"]


def _sibling(path: Path, tag: str) -> Path:
    return path.with_name(f".{path.name}.{tag}-{os.getpid()}-{uuid.uuid4().hex[:8]}")


@contextlib.contextmanager
def replacing_file(
    path: str | os.PathLike, mode: str = "w", *, encoding: str | None = "utf-8", newline=None
) -> Iterator[IO]:
    """Open a temporary sibling of ``path`` for writing; when the block ends without an
    exception the data are flushed to disk and the file is renamed onto ``path``
    (``os.replace``, atomic); on an exception the temporary file is removed and ``path``
    keeps its old content."""
    path = Path(path)
    tmp = _sibling(path, "tmp")
    binary = "b" in mode
    fh = open(  # noqa: SIM115 (closed below, before the rename)
        tmp, mode, encoding=None if binary else encoding, newline=None if binary else newline
    )
    try:
        yield fh
        fh.flush()
        os.fsync(fh.fileno())
        fh.close()
        os.replace(tmp, path)
    except BaseException:
        fh.close()
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


def write_text(path: str | os.PathLike, text: str, *, newline: str | None = None) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with replacing_file(path, "w", newline=newline) as fh:
        fh.write(text)


def write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with replacing_file(path, "wb", encoding=None) as fh:
        fh.write(data)


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False where the
    system cannot."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    ok = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0
    return bool(ok)


def swap_dir_into_place(tmp: Path, path: Path) -> None:
    """Put the complete folder ``tmp`` at ``path``: renamed when ``path`` does not exist,
    exchanged with it atomically where the system can (then the old folder is removed),
    else the old folder is renamed aside first (a reader may then, for an instant, find
    no folder — never a mixed one)."""
    if not path.exists():
        os.rename(tmp, path)
        return
    if _exchange(tmp, path):
        shutil.rmtree(tmp, ignore_errors=True)
        return
    old = _sibling(path, "old")
    os.rename(path, old)
    os.rename(tmp, path)
    shutil.rmtree(old, ignore_errors=True)


@contextlib.contextmanager
def replacing_dir(path: str | os.PathLike) -> Iterator[Path]:
    """A fresh temporary sibling folder of ``path`` to fill; when the block ends without an
    exception it replaces ``path`` whole (:func:`swap_dir_into_place`); on an exception it
    is removed and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _sibling(path, "new")
    tmp.mkdir()
    try:
        yield tmp
        swap_dir_into_place(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
