"""Names of model things as identifiers of emitted code (C, Python, CasADi).

Every name a model file gives (the model, its support, segments, joints, muscles and
markers, sub-muscles of a split, names read from OpenSim) follows one grammar,
:data:`NAME_RULE`: an ASCII letter, then letters, digits or underscores, at most
:data:`MAX_NAME_LENGTH` characters. :func:`check_name` enforces it (a
:class:`~symbio.model.errors.ModelError` naming the key and the rule), so a name is
already an identifier of every target and cannot carry quotes, comment ends, newlines or
other characters into generated code or files.

>>> check_name("m4a", "muscles.m4a")
'm4a'
>>> check_name("m-1", "muscles.m-1", "muscle")
Traceback (most recent call last):
    ...
symbio.model.errors.ModelError: <model>: muscles.m-1: invalid muscle name 'm-1': ...

:func:`identifier` is the one place any other text becomes an identifier (a user's output
folder name, for instance): every other character becomes ``_``.

>>> identifier("m4a"), identifier("S 1"), identifier("1st")
('m4a', 'S_1', 'x_1st')
"""

from __future__ import annotations

import re

from symbio.model.errors import ModelError

__all__ = ["MAX_NAME_LENGTH", "NAME_RULE", "check_name", "identifier", "is_name"]

_NOT_IDENT = re.compile(r"[^A-Za-z0-9_]")

#: the longest name a model may give (identifiers of emitted code derive from names)
MAX_NAME_LENGTH = 64
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
#: the grammar of names, in words (error messages)
NAME_RULE = (
    f"a name is an ASCII letter followed by letters, digits or underscores "
    f"(at most {MAX_NAME_LENGTH} characters), e.g. 'S1', 'elbow', 'm4a'"
)


def is_name(name: object) -> bool:
    """Whether ``name`` follows the name grammar."""
    return (
        isinstance(name, str)
        and len(name) <= MAX_NAME_LENGTH
        and _NAME.fullmatch(name) is not None
    )


def _shown(name: str) -> str:
    text = repr(name)
    return text if len(text) <= 40 else text[:30] + "…" + text[-6:]


def check_name(name: object, key: str, what: str = "") -> str:
    """``name`` when it follows the name grammar; else a :class:`ModelError` at ``key``
    saying what ``what`` (``"muscle"``, ``"joint"``, …) names may be."""
    if is_name(name):
        return name  # type: ignore[return-value]
    label = f"{what} name" if what else "name"
    if not isinstance(name, str):
        raise ModelError(f"expected a {label} (a string), got {type(name).__name__}", key=key)
    if len(name) > MAX_NAME_LENGTH and _NAME.fullmatch(name):
        why = f"{len(name)} characters, more than {MAX_NAME_LENGTH}"
    elif not name:
        why = "it is empty"
    elif not ("A" <= name[0] <= "Z" or "a" <= name[0] <= "z"):
        why = "it does not start with an ASCII letter"
    else:
        bad = next(c for c in name if not (c.isascii() and (c.isalnum() or c == "_")))
        why = f"it contains {bad!r}"
    raise ModelError(f"invalid {label} {_shown(name)}: {why}; {NAME_RULE}", key=key)


def identifier(name: str) -> str:
    """An identifier for ``name``: every other character becomes ``_``; a name not starting
    with a letter gets the prefix ``x_``."""
    out = _NOT_IDENT.sub("_", name)
    return out if out[:1].isalpha() else f"x_{out}"
