"""Quantities with units, converted to SI with pint (never by hand-written factors).

pint and its unit registry take about a second to load, most of a ``symbio solve``; the
plain forms a model file is made of (a number and one of the units of :data:`FAST_UNITS`:
``"3.2 kg"``, ``"0.311 m"``, ``"150 mm^2"``, ``"20 deg"``) are converted without it, by
pint's own factors: pint converts a multiplicative unit as ``magnitude * factor``, and
:data:`FAST_UNITS` holds, for each unit, the float ``factor`` pint computes (the test
``tests/model/test_units.py`` checks every entry against pint, and the conversion of every
quantity of the bundled models and of many generated ones, bit for bit). Everything else
goes to pint.
"""

from __future__ import annotations

import re
from functools import lru_cache
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pint

#: dimension name used in messages → (pint dimensionality string, SI unit)
DIMENSIONS: dict[str, tuple[str, str]] = {
    "mass": ("[mass]", "kg"),
    "length": ("[length]", "m"),
    "area": ("[length] ** 2", "m ** 2"),
    "stress": ("[mass] / [length] / [time] ** 2", "Pa"),
    "inertia": ("[mass] * [length] ** 2", "kg * m ** 2"),
    "acceleration": ("[length] / [time] ** 2", "m / s ** 2"),
    "force": ("[mass] * [length] / [time] ** 2", "N"),
    "angle": ("", "rad"),
    "time": ("[time]", "s"),
    "frequency": ("1 / [time]", "Hz"),
}


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The shared unit registry (pint imported on first use)."""
    import pint

    return pint.UnitRegistry()


#: (unit, dimension, per-angle power) → the factor pint converts that unit to the SI unit of
#: :data:`DIMENSIONS` with (over rad^power), i.e. ``float(Quantity(1, unit).to(si))``; the
#: units are spelled as :func:`_fast_unit` normalizes them (spaces collapsed). Values from
#: pint 0.25 (``tests/model/test_units.py`` recomputes each with the installed pint)
FAST_UNITS: dict[tuple[str, str, int], float] = {
    ("kg", "mass", 0): 1.0,
    ("g", "mass", 0): 0.001,
    ("m", "length", 0): 1.0,
    ("cm", "length", 0): 0.01,
    ("mm", "length", 0): 0.001,
    ("m^2", "area", 0): 1.0,
    ("cm^2", "area", 0): 0.0001,
    ("mm^2", "area", 0): 1e-06,
    ("m**2", "area", 0): 1.0,
    ("cm**2", "area", 0): 0.0001,
    ("mm**2", "area", 0): 1e-06,
    ("Pa", "stress", 0): 1.0,
    ("kPa", "stress", 0): 1000.0,
    ("MPa", "stress", 0): 1000000.0,
    ("kg m^2", "inertia", 0): 1.0,
    ("kg*m^2", "inertia", 0): 1.0,
    ("kg cm^2", "inertia", 0): 0.0001,
    ("kg mm^2", "inertia", 0): 1e-06,
    ("m/s^2", "acceleration", 0): 1.0,
    ("N", "force", 0): 1.0,
    ("rad", "angle", 0): 1.0,
    ("deg", "angle", 0): 0.017453292519943295,
    ("s", "time", 0): 1.0,
    ("Hz", "frequency", 0): 1.0,
    # the units of a polynomial moment arm's coefficients, as symbio.model.paths.effective
    # spells them (value unit / (variable unit)**power)
    ("mm / (deg)**1", "length", 1): 0.057295779513082325,
    ("mm / (deg)**2", "length", 2): 3.282806350011744,
    ("mm / (deg)**3", "length", 3): 188.09094881441942,
    ("m / (rad)**1", "length", 1): 1.0,
    ("m / (rad)**2", "length", 2): 1.0,
    ("m / (rad)**3", "length", 3): 1.0,
    ("mm / (rad)**1", "length", 1): 0.001,
    ("mm / (rad)**2", "length", 2): 0.001,
    ("mm / (rad)**3", "length", 3): 0.001,
}

# a decimal number as pint reads it: digits without a point or an exponent are an int
# (which matters for the sign of zero: pint reads "-0" as the int 0), anything else a float
_FAST_INT = re.compile(r"[+-]?(?:0|[1-9][0-9]{0,17})")
_FAST_FLOAT = re.compile(
    r"[+-]?(?:(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?|[0-9]+[eE][+-]?[0-9]{1,3})"
)
_FAST_QUANTITY = re.compile(r"[ \t]*([^ \t]+)[ \t]+(.+?)[ \t]*")
_SPACES = re.compile(r"[ \t]+")


def fast_to_si(value: str, dimension: str, per_angle_power: int = 0) -> float | None:
    """``value`` in SI without pint when it is a plain quantity — a decimal number, spaces
    and a unit of :data:`FAST_UNITS` of that dimension — else None (then pint decides).
    Bit for bit pint's result: ``magnitude * factor`` with pint's factor."""
    if len(value) > MAX_QUANTITY_LENGTH:
        return None
    m = _FAST_QUANTITY.fullmatch(value)
    if m is None:
        return None
    factor = fast_factor(m.group(2), dimension, per_angle_power)
    if factor is None:
        return None
    number = m.group(1)
    if _FAST_INT.fullmatch(number):
        magnitude: int | float = int(number)
    elif _FAST_FLOAT.fullmatch(number):
        magnitude = float(number)
    else:
        return None
    return float(magnitude * factor)


def fast_factor(unit: str, dimension: str, per_angle_power: int = 0) -> float | None:
    """pint's factor from ``unit`` to the SI unit of ``dimension`` (over rad^power) when
    :data:`FAST_UNITS` has it, else None."""
    return FAST_UNITS.get((_SPACES.sub(" ", unit.strip(" \t")), dimension, per_angle_power))


#: the unit names of :data:`FAST_UNITS`
_FAST_NAMES = frozenset(unit for unit, _, _ in FAST_UNITS)


class UnitError(ValueError):
    """A value that is not a quantity of the expected dimension."""


# -- what a quantity string may be, checked before pint sees it ---------------------------------
# pint evaluates what it parses: "10**10**10 kg" computes a number with ten billion digits and
# never returns. Only this grammar reaches it: a number, then unit names with small integer
# powers (no chained powers, no numbers inside the unit), '*', '/', '·' or spaces between them
# and one level of parentheses.

#: longest quantity or unit string read (the longest a model needs is about 30 characters)
MAX_QUANTITY_LENGTH = 100

_S = "[ \t]*"  # spaces and tabs only: no line breaks or control characters reach pint
_NUMBER = r"[+-]?(?:(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]{1,3})?|(?i:nan|inf))"
_NAME = r"(?:°|%|[^\W\d_])\w*"
#: a power of one name or group: an integer of at most two digits (no chained powers)
_POWER = (
    rf"(?:{_S}(?:\^|\*\*){_S}(?:[+-]?[0-9]{{1,2}}|\({_S}[+-]?[0-9]{{1,2}}{_S}\))"
    "|⁻?[⁰¹²³⁴⁵⁶⁷⁸⁹]{1,2})"
)
_OP = rf"(?:{_S}[*/·]{_S}|[ \t]+)"
_FACTOR = rf"{_NAME}{_POWER}?"
_PLAIN = rf"{_FACTOR}(?:{_OP}{_FACTOR})*"
_TERM = rf"(?:{_FACTOR}|\({_S}{_PLAIN}{_S}\){_POWER}?)"  # one level of parentheses
_UNITS = rf"{_TERM}(?:{_OP}{_TERM})*"
_UNIT_PATTERN = rf"{_S}(?:/{_S})?{_UNITS}{_S}"
_QUANTITY_PATTERN = rf"{_S}{_NUMBER}(?:{_S}/{_S}{_UNITS}|{_S}(?:[*·]{_S})?{_UNITS})?{_S}"


@lru_cache(maxsize=4)
def _grammar(pattern: str) -> re.Pattern[str]:
    """The compiled grammar (compiled on first use: about 10 ms, and the plain forms of
    :data:`FAST_UNITS` never need it)."""
    return re.compile(pattern)

QUANTITY_FORM = (
    "a quantity is a number and a unit, such as '150 mm^2', '0.75 MPa', '9.81 m/s^2', "
    "'0.035 kg m^2' or '1.0 mm/deg^3' (unit names with integer powers ^2 or **2, "
    "joined by spaces, '*' or '/')"
)


def check_quantity_text(value: str) -> None:
    """Raise :class:`UnitError` unless ``value`` has the form of a quantity: a number (with
    an optional exponent) and unit names with small integer powers — checked before the
    units library evaluates anything (see :data:`QUANTITY_FORM`)."""
    _check_form(value, _QUANTITY_PATTERN, "quantity", QUANTITY_FORM)


def check_unit_text(value: str) -> None:
    """Raise :class:`UnitError` unless ``value`` has the form of a unit (``'mm'``,
    ``'deg'``, ``'m/s^2'``): unit names with small integer powers, no numbers."""
    if len(value) <= MAX_QUANTITY_LENGTH and _SPACES.sub(" ", value.strip(" \t")) in _FAST_NAMES:
        return  # a unit of FAST_UNITS (each within the grammar: tests/model/test_units.py)
    _check_form(
        value,
        _UNIT_PATTERN,
        "unit",
        "a unit is unit names with integer powers, such as 'mm', 'deg', 'm/s^2' or 'kg m^2'",
    )


def _check_form(value: str, pattern: str, what: str, form: str) -> None:
    if len(value) > MAX_QUANTITY_LENGTH:
        raise UnitError(
            f"cannot read a string of {len(value)} characters as a {what} (at most "
            f"{MAX_QUANTITY_LENGTH}): {form}"
        )
    if not _grammar(pattern).fullmatch(value):
        raise UnitError(f"cannot read {value!r} as a {what}: {form}")


def to_si(value: object, dimension: str, *, per_angle_power: int = 0) -> float:
    """Convert ``value`` (a number meaning SI, or a string like ``"150 mm^2"``) to a float
    in the SI unit of ``dimension`` (a key of :data:`DIMENSIONS`).

    ``per_angle_power = k`` asks for a quantity per angleᵏ (a polynomial coefficient in
    mm/degᵏ), returned in SI/radᵏ.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitError(f"expected {_a(dimension)} (a number in SI or a string with units)")
    if not isinstance(value, str):
        try:
            return float(value)
        except OverflowError:
            raise UnitError(f"expected a finite {dimension}, got {value!r}") from None
    return _string_to_si(value, dimension, per_angle_power)


@lru_cache(maxsize=4096)
def _string_to_si(value: str, dimension: str, per_angle_power: int) -> float:
    """:func:`to_si` of a string (cached: a model file repeats its units, and pint is slow;
    a string that is no quantity raises each time)."""
    fast = fast_to_si(value, dimension, per_angle_power)  # a plain form: within the grammar
    if fast is not None:
        return fast
    check_quantity_text(value)
    return _pint_to_si(value, dimension, per_angle_power)


def _pint_to_si(value: str, dimension: str, per_angle_power: int) -> float:
    """:func:`to_si` of a string (checked by :func:`check_quantity_text`) with pint."""
    import pint

    ureg = registry()
    try:
        q = ureg.Quantity(value)
    except Exception as exc:  # pint raises many types for unparsable input
        raise UnitError(f"cannot read {value!r} as a quantity: {exc}") from None
    if not isinstance(q, pint.Quantity):
        try:
            return float(q)
        except (TypeError, ValueError, OverflowError) as exc:
            raise UnitError(f"cannot read {value!r} as a quantity: {exc}") from None
    dim, si = DIMENSIONS[dimension]
    target = ureg.Unit(si)
    if per_angle_power:
        target = target / ureg.radian**per_angle_power
    expected = ureg.Quantity(1, si).dimensionality
    if q.dimensionality != expected:
        what = f"{dimension} per angle^{per_angle_power}" if per_angle_power else dimension
        raise UnitError(
            f"expected a {what} (e.g. {_example(dimension, per_angle_power)}), "
            f"got {value!r} with dimension {q.dimensionality or 'dimensionless'}"
        )
    # pint treats angles as dimensionless: check the power of the angle units here ("25 mm/deg"
    # is no length, "50 %" no angle); a bare number ("65") is in SI
    angle_power = -per_angle_power if per_angle_power else int(dimension == "angle")
    if dict(q.unit_items()) and _angle_power(q) != angle_power:
        what = f"{dimension} per angle^{per_angle_power}" if per_angle_power else dimension
        units = f" (its unit has angle^{_angle_power(q):g})"
        raise UnitError(
            f"expected {_a(what)} (e.g. {_example(dimension, per_angle_power)}), got {value!r}"
            + units
        )
    try:
        out = float(q.to(target).magnitude)
    except Exception as exc:
        raise UnitError(f"cannot convert {value!r} to {target}: {exc}") from None
    return out


def shown(value: object) -> str:
    """``repr`` of a value for a message, numbers as plain Python numbers: ``-0.4``, not
    NumPy's ``np.float64(-0.4)``."""
    if hasattr(value, "item") and type(value).__module__ == "numpy":
        value = value.item()  # a NumPy scalar
    if isinstance(value, float):
        return repr(float(value))
    if isinstance(value, int) and not isinstance(value, bool):
        return repr(int(value))
    if isinstance(value, (list, tuple)):
        inner = ", ".join(shown(v) for v in value)
        if isinstance(value, list):
            return f"[{inner}]"
        return f"({inner},)" if len(value) == 1 else f"({inner})"
    return repr(value)


def _a(what: str) -> str:
    """``what`` with its indefinite article: "a mass", "an angle", "an area"."""
    return ("an " if what[:1] in "aeiou" else "a ") + what


def _angle_power(q: pint.Quantity) -> float:
    """The total power of angle units (rad, deg, …) in ``q``'s unit: −3 for mm/deg³."""
    total = 0.0
    for name, exponent in q.unit_items():
        root = registry().Quantity(1, name).to_root_units()
        total += exponent * dict(root.unit_items()).get("radian", 0)
    return total


def _example(dimension: str, per_angle_power: int) -> str:
    examples = {
        "mass": "'3.2 kg'",
        "length": "'25 mm'",
        "area": "'150 mm^2'",
        "stress": "'0.75 MPa'",
        "inertia": "'0.035 kg m^2'",
        "acceleration": "'9.81 m/s^2'",
        "force": "'24.5 N'",
        "angle": "'90 deg'",
    }
    if per_angle_power:
        return f"'1.0 mm/deg^{per_angle_power}'"
    return examples[dimension]
