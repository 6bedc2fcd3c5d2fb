"""A small typed reader over a parsed TOML document that tracks key paths.

Every accessor raises :class:`~symbio.model.errors.ModelError` naming the key path and
what was expected; :meth:`Table.finish` rejects unknown keys with a did-you-mean.
"""

from __future__ import annotations

import math
from typing import Any

from symbio.model.errors import ModelError, did_you_mean
from symbio.model.types import Point
from symbio.model.units import UnitError, shown, to_si

_MISSING = object()


def _type_name(value: object) -> str:
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "an array",
        dict: "a table",
    }.get(type(value), type(value).__name__)


class Table:
    """A TOML table with the key path it was reached by."""

    def __init__(self, data: Any, path: str = "") -> None:
        if not isinstance(data, dict):
            raise ModelError(f"expected a table, got {_type_name(data)}", key=path)
        self.data = data
        self.path = path
        self._used: set[str] = set()

    # -- helpers --------------------------------------------------------------------------
    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error(self, name: str, message: str) -> ModelError:
        return ModelError(message, key=self.key(name))

    def has(self, name: str) -> bool:
        return name in self.data

    def raw(self, name: str, default: Any = _MISSING) -> Any:
        self._used.add(name)
        if name not in self.data:
            if default is _MISSING:
                # a misspelt key ('mas' for 'mass') is the likelier mistake: name it
                unread = [k for k in self.data if isinstance(k, str) and k not in self._used]
                for k in unread:
                    if did_you_mean(name, [k]):
                        raise ModelError(
                            f"unknown key '{k}' (did you mean '{name}'?); "
                            f"'{name}' is required here",
                            key=self.key(k),
                        )
                raise ModelError(f"missing required key '{name}'", key=self.key(name))
            return default
        return self.data[name]

    def finish(self) -> None:
        """Reject keys that no accessor asked for."""
        for k in self.data:
            if k not in self._used:
                hint = did_you_mean(k, sorted(self._used))
                allowed = ", ".join(sorted(self._used))
                raise ModelError(
                    f"unknown key '{k}'{hint}; allowed here: {allowed}", key=self.key(k)
                )

    # -- typed accessors ------------------------------------------------------------------
    def table(self, name: str, default: Any = _MISSING) -> Table:
        value = self.raw(name, default)
        if value is None:
            value = {}
        if not isinstance(value, dict):
            raise self.error(name, f"expected a table, got {_type_name(value)}")
        return Table(value, self.key(name))

    def string(self, name: str, default: Any = _MISSING, choices: tuple[str, ...] = ()) -> str:
        value = self.raw(name, default)
        if not isinstance(value, str):
            raise self.error(name, f"expected a string, got {_type_name(value)}")
        if choices and value not in choices:
            raise self.error(
                name,
                f"expected one of {', '.join(repr(c) for c in choices)}, got {value!r}"
                + did_you_mean(value, choices),
            )
        return value

    def integer(self, name: str, default: Any = _MISSING, minimum: int | None = None) -> int:
        value = self.raw(name, default)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"expected an integer, got {_type_name(value)}")
        if minimum is not None and value < minimum:
            raise self.error(name, f"expected an integer ≥ {minimum}, got {value}")
        return value

    def quantity(
        self,
        name: str,
        dimension: str,
        default: Any = _MISSING,
        *,
        positive: bool = False,
        nonnegative: bool = False,
    ) -> float:
        value = self.raw(name, default)
        return check_quantity(
            value, dimension, self.key(name), positive=positive, nonnegative=nonnegative
        )

    def vector(self, name: str, dimension: str, default: Any = _MISSING) -> tuple[float, float]:
        value = self.raw(name, default)
        return check_vector(value, dimension, self.key(name))

    def array(self, name: str, default: Any = _MISSING) -> list[Any]:
        value = self.raw(name, default)
        if not isinstance(value, list):
            raise self.error(name, f"expected an array, got {_type_name(value)}")
        return value


def check_quantity(
    value: Any,
    dimension: str,
    key: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    per_angle_power: int = 0,
) -> float:
    """Convert one value to SI, naming ``key`` in any error."""
    try:
        x = to_si(value, dimension, per_angle_power=per_angle_power)
    except UnitError as exc:
        raise ModelError(str(exc), key=key) from None
    if not math.isfinite(x):
        raise ModelError(f"expected a finite {dimension}, got {shown(value)}", key=key)
    if positive and not x > 0:
        raise ModelError(f"expected a positive {dimension}, got {shown(value)}", key=key)
    if nonnegative and not x >= 0:
        raise ModelError(f"expected a non-negative {dimension}, got {shown(value)}", key=key)
    if abs(x) > MAX_MAGNITUDE or (positive and x < 1 / MAX_MAGNITUDE):
        raise ModelError(
            f"expected a {dimension} between {1 / MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g} in "
            f"magnitude (SI units), got {shown(value)}: a value so far out makes the "
            "computations overflow",
            key=key,
        )
    return x


#: the largest magnitude of a quantity in SI units (and, inverted, the smallest of a
#: positive one): far beyond any body, and far from overflowing when squared or inverted
MAX_MAGNITUDE = 1e15


def check_vector(value: Any, dimension: str, key: str) -> tuple[float, float]:
    """A pair of quantities ``[a, b]``."""
    if not isinstance(value, list) or len(value) != 2:
        got = f"{len(value)} items" if isinstance(value, list) else _type_name(value)
        raise ModelError(f"expected a pair [a, b] of {dimension}s, got {got}", key=key)
    a = check_quantity(value[0], dimension, f"{key}[0]")
    b = check_quantity(value[1], dimension, f"{key}[1]")
    return (a, b)


def parse_point(value: Any, key: str, bodies: list[str], *, need_at: bool = True) -> Point:
    """A point ``{body, at = [ξ, η]}`` fixed on one of ``bodies`` (``need_at=False``: the
    body alone, at its origin)."""
    t = Table(value, key)
    body = t.string("body")
    if body not in bodies:
        raise t.error("body", f"unknown body '{body}'{did_you_mean(body, bodies)}")
    at = t.vector("at", "length") if need_at else (0.0, 0.0)
    t.finish()
    return Point(body=body, at=at)
