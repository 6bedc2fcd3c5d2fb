"""The error every motion reader and converter raises: :class:`MotionError`."""

from __future__ import annotations

from pathlib import Path

from symbio.model.errors import one_line


class MotionError(ValueError):
    """Motion data that cannot be used: a malformed file, a missing or unknown column,
    missing values (NaN), time that does not increase, markers that cannot give a segment's
    angle, ...

    ``str(err)`` reads ``FILE: column 'C' (line N): MESSAGE`` — the file (or the data's
    ``source``), the column and the line where they are known, and what was expected.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        column: str | None = None,
        line: int | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file not in (None, "") else None
        self.column = column
        self.line = line
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.file or "<motion data>"
        if self.column is not None:
            where += f": column '{self.column}'"
        if self.line is not None:
            where += f" (line {self.line})"
        return one_line(f"{where}: {self.message}")
