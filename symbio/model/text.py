"""Free text of a model (title, full names, assumptions, notes, file names) as it may
appear in outputs.

Names follow a grammar (:mod:`symbio.model.names`); free text does not, so every place it
lands escapes it for that place. :func:`one_line` is the common first step: the text on
one line, without control characters (tab, CR, NUL, …) or Unicode line and paragraph
separators, so that it cannot end a comment line, a header line or a table row early.
The targets' own escapes build on it: C comments and Python string literals
(:mod:`symbio.codegen.escape`), Markdown cells (:func:`symbio.studies.tables.md_cell`),
CSV and .sto header lines (:mod:`symbio.motion.formats`).

>>> one_line("flexion\\n#include <evil.h>\\ttab\\x00nul\\u2028sep")
'flexion #include <evil.h> tab nul sep'
>>> one_line("x" * 30, limit=10)
'xxxxxxxxx…'
"""

from __future__ import annotations

__all__ = ["one_line"]


def one_line(text: object, limit: int | None = None) -> str:
    """``text`` on one line: every character that is not printable (line breaks, tabs, NUL,
    other control characters, U+2028/U+2029, …) becomes a space, runs of spaces one space,
    and the ends are stripped; longer than ``limit`` characters, it is cut with ``…``."""
    out = " ".join("".join(c if c.isprintable() else " " for c in str(text)).split())
    if limit is not None and len(out) > limit:
        out = out[: max(limit - 1, 0)] + "…"
    return out
