"""The one error a model file can raise: :class:`ModelError`, naming file, key and line."""

from __future__ import annotations

import difflib
import re
import unicodedata
from pathlib import Path


def one_line(text: str) -> str:
    """``text`` with line breaks, tabs and other control or format characters escaped
    (``\\n``, ``\\x00``, ``\\u2028``): an error message echoes what a file holds, and
    stays one line that cannot pose as another."""
    out = []
    for ch in text:
        cat = unicodedata.category(ch)
        if ch == " " or cat[0] not in "CZ":
            out.append(ch)
        elif ch in "\n\t\r":
            out.append({"\n": "\\n", "\t": "\\t", "\r": "\\r"}[ch])
        else:
            n = ord(ch)
            out.append(
                f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}" if n < 0x10000 else f"\\U{n:08x}"
            )
    return "".join(out)


class ModelError(Exception):
    """A malformed or inconsistent model file.

    ``str(err)`` reads ``FILE: KEY (line N): MESSAGE`` — the file, the dotted key path
    in the document, the line where it stands when it can be found, and what was
    expected. The command line prints it and exits with status 2.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        key: str = "",
        line: int | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.key = key
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.file or "<model>"
        if self.key:
            where += f": {self.key}"
        if self.line is not None:
            where += f" (line {self.line})"
        return one_line(f"{where}: {self.message}")

    def located(self, file: str | Path | None, text: str | None) -> ModelError:
        """A copy with the file filled in and the line looked up in ``text``."""
        line = self.line
        same_file = self.file is None or file is None or str(file) == self.file
        if line is None and text is not None and self.key and same_file:
            line = find_line(text, self.key)
        return ModelError(self.message, file=self.file or file, key=self.key, line=line)


def did_you_mean(word: str, choices: list[str] | tuple[str, ...]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or ``''``."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""


_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEYLINE = re.compile(r"^\s*([A-Za-z0-9_\-\.\"' ]+?)\s*=")


def _split_key(key: str) -> list[str]:
    parts = [p.strip().strip("\"'") for p in key.split(".")]
    return [p for p in parts if p]


def _key_steps(key: str) -> list[str]:
    """``a.b[1].c`` → ``['a', 'b', '[1]', 'c']`` (indices kept as their own steps)."""
    steps: list[str] = []
    for part in _split_key(key):
        name, *indices = part.split("[")
        if name.strip():
            steps.append(name.strip())
        steps.extend(f"[{i.rstrip(']').strip()}]" for i in indices)
    return steps


def find_line(text: str, key: str) -> int | None:
    """Best-effort line number (1-based) of dotted ``key`` in TOML ``text``.

    Tracks ``[table]`` and ``[[array of tables]]`` headers (``changes[1].muscle`` is looked
    up in the second ``[[changes]]``) and ``key =`` lines; indices into inline arrays
    (``points[1]``) and keys inside inline tables fall back to the nearest enclosing key
    that is found; a key that is only a prefix of what the file writes (``joints`` when
    the file has ``[joints.S]``) goes to its first line.
    """
    want = _key_steps(key)
    table: list[str] = []
    counts: dict[tuple[str, ...], int] = {}  # array-of-tables path → entries so far
    best: tuple[int, int] | None = None  # (matched depth, line)
    first_inside: int | None = None
    for number, raw in enumerate(text.splitlines(), start=1):
        h = _HEADER.match(raw)
        if h:
            parts = _split_key(h.group(2))
            table = []
            for i, part in enumerate(parts):
                table.append(part)
                if h.group(1) == "[[" and i == len(parts) - 1:
                    n = counts.get(tuple(table), 0)
                    counts[tuple(table)] = n + 1
                    table.append(f"[{n}]")
                elif tuple(table) in counts:
                    table.append(f"[{counts[tuple(table)] - 1}]")
            full = table
        else:
            k = _KEYLINE.match(raw)
            if not k or raw.lstrip().startswith("#"):
                continue
            full = table + _split_key(k.group(1))
        depth = 0
        for a, b in zip(full, want, strict=False):
            if a != b:
                break
            depth += 1
        if depth == len(want) and depth < len(full) and first_inside is None:
            first_inside = number
        if depth == len(full) and depth > 0 and (best is None or depth > best[0]):
            best = (depth, number)
            if depth == len(want):
                return number
    if first_inside is not None:
        return first_inside
    return best[1] if best else None
