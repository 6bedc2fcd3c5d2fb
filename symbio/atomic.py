"""Outputs written whole or not at all.

Every file and folder symbio writes goes first to a temporary sibling (same folder, so the
same file system) and is then renamed into place: after any interruption — Ctrl-C,
SIGKILL, a full disk — a reader sees the complete old or the complete new output, never a
mix (../shared/DESIGN.md, "Trust"). :func:`write_text`, :func:`write_bytes` and
:func:`replacing_file` are for files written from Python, :func:`replacing_path` for
writers that want a file name (matplotlib, ezc3d, OpenSim), :func:`replacing_dir` for
folders (kernel packages, reports). Errors name the output, not its temporary sibling;
what a killed writer left is swept by the next write of the same output.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_text(d / "a.txt", "hello\\n")
>>> (d / "a.txt").read_text()
'hello\\n'
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import shutil
import stat
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import IO

__all__ = [
    "replacing_dir", "replacing_file", "replacing_path", "sweep", "write_bytes", "write_text",
]


def _sibling(path: Path, tag: str, suffix: str = "") -> Path:
    """A fresh temporary sibling name (unique per process and per call, so per thread)."""
    return path.with_name(f".{path.name}.{tag}-{os.getpid()}-{uuid.uuid4().hex[:8]}{suffix}")


#: the temporary siblings of ``.<name>.``: tag, process id, random part (and a suffix)
_LEFTOVER = re.compile(r"(tmp|new|old)-(\d+)-[0-9a-f]{8}(?:\.\w+)?$")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # another user's process
        return True
    return True


def sweep(path: str | os.PathLike) -> None:
    """Remove what interrupted writers of ``path`` left beside it (as every write of
    ``path`` does first): for a command that finds its output up to date."""
    target = _target(Path(path))
    if target is not None:
        _sweep(target)


def _sweep(path: Path) -> None:
    """Remove the temporary siblings of ``path`` that interrupted writers (processes no
    longer running) left behind; an old folder set aside just before an interruption is
    put back when ``path`` is missing."""
    prefix = f".{path.name}."
    try:
        with os.scandir(path.parent) as it:
            names = [e.name for e in it if e.name.startswith(prefix)]
    except OSError:
        return
    for name in names:
        m = _LEFTOVER.match(name, len(prefix))
        if not m or _alive(int(m.group(2))):
            continue
        left = path.parent / name
        with contextlib.suppress(OSError):
            if m.group(1) == "old" and not os.path.lexists(path):
                os.rename(left, path)
            elif left.is_dir() and not left.is_symlink():
                shutil.rmtree(left, ignore_errors=True)
            else:
                left.unlink()


def _target(path: Path) -> Path | None:
    """The file a rename replaces for ``path``: ``path`` itself, or the file a symbolic
    link names (the link is kept); None for what a rename must not replace (a device or a
    pipe such as ``/dev/stdout``, ``/dev/null``), which is written directly."""
    try:
        st = os.stat(path)
    except OSError:
        st = None
    if st is not None and not (stat.S_ISREG(st.st_mode) or stat.S_ISDIR(st.st_mode)):
        return None
    return Path(os.path.realpath(path)) if os.path.islink(path) else path


def _named(exc: BaseException, tmp: Path, path: Path) -> BaseException:
    """An OSError about the temporary sibling ``tmp`` (or a file inside it) restated about
    the output ``path``, so that a message names the file the user asked for."""
    if not isinstance(exc, OSError) or exc.errno is None:
        return exc
    name = os.fspath(exc.filename) if exc.filename is not None else None
    if name is None or name == os.fspath(tmp):
        where = path
    elif name.startswith(os.fspath(tmp) + os.sep):
        where = path / os.path.relpath(name, tmp)
    else:
        return exc
    new = OSError(exc.errno, exc.strerror, os.fspath(where))  # the errno's subclass
    new.__cause__ = exc
    return new


def _keep_mode(target: Path, fd: int | None, tmp: Path | None = None) -> None:
    """Give the new file the permission bits of the file it replaces (best effort)."""
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
        if fd is not None:
            os.fchmod(fd, mode)
        elif tmp is not None:
            os.chmod(tmp, mode)
    except OSError:
        pass


def _fsync(path: Path, directory: bool = False) -> None:
    """Flush a file (or, best effort, a folder entry) to disk."""
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    except OSError:
        if directory:
            return
        raise
    try:
        os.fsync(fd)
    except OSError:
        if not directory:
            raise
    finally:
        os.close(fd)


@contextlib.contextmanager
def replacing_file(
    path: str | os.PathLike, mode: str = "w", *, encoding: str | None = "utf-8", newline=None
) -> Iterator[IO]:
    """Open a temporary sibling of ``path`` for writing; when the block ends without an
    exception the data are flushed to disk and the file is renamed onto ``path``
    (``os.replace``, atomic); on an exception the temporary file is removed and ``path``
    keeps its old content. An OSError (a full disk: ENOSPC; a file size limit: EFBIG)
    names ``path``, not the temporary file. A device or pipe (``/dev/stdout``) is written
    directly; a symbolic link is kept and the file it names replaced."""
    path = Path(path)
    binary = "b" in mode
    kw = {"encoding": None if binary else encoding, "newline": None if binary else newline}
    target = _target(path)
    if target is None:
        with open(path, mode, **kw) as fh:
            yield fh
        return
    _sweep(target)
    tmp = _sibling(target, "tmp")
    try:  # "x": a fresh file, never one planted at the temporary name
        fh = open(tmp, mode.replace("w", "x"), **kw)  # noqa: SIM115 (closed before the rename)
    except OSError as exc:
        raise _named(exc, tmp, path) from None
    try:
        yield fh
        fh.flush()
        _keep_mode(target, fh.fileno())
        os.fsync(fh.fileno())
        fh.close()
        os.replace(tmp, target)
        _fsync(target.parent, directory=True)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            fh.close()  # may fail again, flushing what the disk had no room for
        with contextlib.suppress(OSError):
            tmp.unlink()
        new = _named(exc, tmp, path)
        if new is exc:
            raise
        raise new from exc


@contextlib.contextmanager
def replacing_path(path: str | os.PathLike, *, suffix: str = "") -> Iterator[Path]:
    """A temporary sibling path of ``path`` (ending in ``suffix``) for writers that want a
    file name (matplotlib, ezc3d, OpenSim, a C compiler): when the block ends without an
    exception the file written there is flushed to disk and renamed onto ``path``; on an
    exception, or when nothing was written, it is removed and ``path`` keeps its old
    content. Errors name ``path``, as :func:`replacing_file`'s do."""
    path = Path(path)
    target = _target(path)
    if target is None:
        yield path
        return
    _sweep(target)
    tmp = _sibling(target, "tmp", suffix)
    try:
        yield tmp
        if not tmp.is_file():
            raise FileNotFoundError(errno.ENOENT, "nothing was written", os.fspath(tmp))
        _keep_mode(target, None, tmp)
        _fsync(tmp)
        os.replace(tmp, target)
        _fsync(target.parent, directory=True)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        new = _named(exc, tmp, path)
        if new is exc:
            raise
        raise new from exc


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
    exception its files are flushed to disk and it replaces ``path`` whole
    (:func:`swap_dir_into_place`); on an exception it is removed and ``path`` is left as it
    was. An OSError about a file in the temporary folder names that file in ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _sweep(path)
    tmp = _sibling(path, "new")
    tmp.mkdir()
    try:
        yield tmp
        for folder, _dirs, files in os.walk(tmp):
            for f in files:
                if not os.path.islink(os.path.join(folder, f)):
                    _fsync(Path(folder, f))
            _fsync(Path(folder), directory=True)
        swap_dir_into_place(tmp, path)
        _fsync(path.parent, directory=True)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        new = _named(exc, tmp, path)
        if new is exc:
            raise
        raise new from exc
