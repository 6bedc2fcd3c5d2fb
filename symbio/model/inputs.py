"""Reading an input file with bounds: a regular file of at most so many bytes.

``symbio check /dev/zero`` would read without end and a FIFO would block before the first
byte: :func:`read_input` refuses anything but a regular file (checked on the open file,
which is opened without blocking) and reads at most ``max_bytes``. The model loader and
the motion readers turn :class:`InputFileError` into their own located errors.
"""

from __future__ import annotations

import os
import stat

_CHUNK = 1 << 20


class InputFileError(Exception):
    """An input file that is not read: not a regular file, or too large."""


def _size(n: int) -> str:
    """``1234567`` → ``'1.2 MB'`` (decimal units, as a file manager shows them)."""
    for unit, scale in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= scale:
            return f"{n / scale:.1f} {unit}"
    return f"{n} bytes"


def read_input(path: str | os.PathLike, max_bytes: int, what: str = "file") -> bytes:
    """The bytes of ``path``, a regular file of at most ``max_bytes``.

    Raises FileNotFoundError, IsADirectoryError or another OSError as :func:`open` does,
    and :class:`InputFileError` for a FIFO, device or socket (``/dev/zero``, a named pipe)
    or a file larger than ``max_bytes`` — with a message saying what was expected.

    >>> read_input("/dev/zero", 100)
    Traceback (most recent call last):
    ...
    symbio.model.inputs.InputFileError: is a character device, not a regular file (expected a file)
    """
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    fd = os.open(os.fspath(path), flags)  # O_NONBLOCK: opening a FIFO does not wait
    try:
        _check(os.fstat(fd), path, max_bytes, what)
        os.set_blocking(fd, True)
        parts: list[bytes] = []
        total = 0
        while True:  # the size may be wrong (/proc) or change: read at most max_bytes + 1
            chunk = os.read(fd, min(_CHUNK, max_bytes + 1 - total))
            if not chunk:
                break
            parts.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise InputFileError(_too_large(None, max_bytes, what))
        return b"".join(parts)
    finally:
        os.close(fd)


def check_input(path: str | os.PathLike, max_bytes: int, what: str = "file") -> int:
    """The size of ``path`` when :func:`read_input` would read it (for a reader that opens
    the file itself, like ezc3d), else the error :func:`read_input` raises."""
    return _check(os.stat(path), path, max_bytes, what)


def _check(st: os.stat_result, path: str | os.PathLike, max_bytes: int, what: str) -> int:
    mode = st.st_mode
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(21, "Is a directory", os.fspath(path))
    if not stat.S_ISREG(mode):
        kind = (
            "a named pipe (FIFO)" if stat.S_ISFIFO(mode)
            else "a character device" if stat.S_ISCHR(mode)
            else "a block device" if stat.S_ISBLK(mode)
            else "a socket" if stat.S_ISSOCK(mode)
            else "a special file"
        )
        raise InputFileError(f"is {kind}, not a regular file (expected {_a(what)})")
    if st.st_size > max_bytes:
        raise InputFileError(_too_large(st.st_size, max_bytes, what))
    return st.st_size


def read_input_text(path: str | os.PathLike, max_bytes: int, what: str = "file") -> str:
    """:func:`read_input` decoded as UTF-8 (UnicodeDecodeError if it is not)."""
    return read_input(path, max_bytes, what).decode("utf-8")


def _too_large(size: int | None, max_bytes: int, what: str) -> str:
    has = f"has {_size(size)}" if size is not None else "is larger than that"
    return f"is too large for {_a(what)}: at most {_size(max_bytes)} are read, this file {has}"


def _a(what: str) -> str:
    return ("an " if what[:1] in "aeiou" else "a ") + what

