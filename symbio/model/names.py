"""Names of model things as identifiers of emitted code (C, Python, CasADi).

:func:`identifier` is the one place a model name becomes an identifier: ASCII letters,
digits and underscores, starting with a letter.

>>> identifier("m4a"), identifier("S 1"), identifier("1st")
('m4a', 'S_1', 'x_1st')
"""

from __future__ import annotations

import re

__all__ = ["identifier"]

_NOT_IDENT = re.compile(r"[^A-Za-z0-9_]")


def identifier(name: str) -> str:
    """An identifier for ``name``: every other character becomes ``_``; a name not starting
    with a letter gets the prefix ``x_``."""
    out = _NOT_IDENT.sub("_", name)
    return out if out[:1].isalpha() else f"x_{out}"
