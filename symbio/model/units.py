"""Quantities with units, converted to SI with pint (never by hand-written factors)."""

from __future__ import annotations

from functools import lru_cache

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
}


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The shared unit registry."""
    return pint.UnitRegistry()


class UnitError(ValueError):
    """A value that is not a quantity of the expected dimension."""


def to_si(value: object, dimension: str, *, per_angle_power: int = 0) -> float:
    """Convert ``value`` (a number meaning SI, or a string like ``"150 mm^2"``) to a float
    in the SI unit of ``dimension`` (a key of :data:`DIMENSIONS`).

    ``per_angle_power = k`` asks for a quantity per angleᵏ (a polynomial coefficient in
    mm/degᵏ), returned in SI/radᵏ.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UnitError(f"expected a {dimension} (a number in SI or a string with units)")
    if not isinstance(value, str):
        try:
            return float(value)
        except OverflowError:
            raise UnitError(f"expected a finite {dimension}, got {value!r}") from None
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
    if per_angle_power and _angle_power(q) != -per_angle_power:
        # pint treats angles as dimensionless: check the power of the angle units here
        raise UnitError(
            f"expected a {dimension} per angle^{per_angle_power} "
            f"(e.g. {_example(dimension, per_angle_power)}), got {value!r}"
        )
    try:
        out = float(q.to(target).magnitude)
    except Exception as exc:
        raise UnitError(f"cannot convert {value!r} to {target}: {exc}") from None
    return out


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
