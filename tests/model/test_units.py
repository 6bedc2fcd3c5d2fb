"""The conversion of quantity strings without pint (``symbio.model.units.fast_to_si``) is
pint's, bit for bit: every factor of ``FAST_UNITS``, every quantity of the bundled models
and of the test models, and many generated numbers and spellings."""

from __future__ import annotations

import math
import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symbio.model import load_model
from symbio.model import units as U
from symbio.model.bundled import bundled_models

from ._util import ROOT

TEST_MODELS = sorted((ROOT / "tests" / "data").glob("*.toml"))


def bits(x: float) -> bytes:
    """The float's bytes: equal bits, so 0.0 and -0.0 differ."""
    return struct.pack("<d", x)


def pint_value(value: str, dimension: str, power: int = 0) -> float:
    return U._pint_to_si(value, dimension, power)


@pytest.mark.parametrize("key", sorted(U.FAST_UNITS), ids=lambda k: f"{k[0]}-{k[1]}-{k[2]}")
def test_every_factor_is_pints(key):
    unit, dimension, power = key
    assert bits(U.FAST_UNITS[key]) == bits(pint_value(f"1 {unit}", dimension, power))
    assert bits(U.fast_to_si(f"1 {unit}", dimension, power)) == bits(U.FAST_UNITS[key])


def _recorded_calls(monkeypatch, files) -> list[tuple[str, str, int, float | None]]:
    """(value, dimension, power, fast result) of every quantity string read while loading
    ``files``."""
    calls: list[tuple[str, str, int, float | None]] = []
    original = U.fast_to_si

    def recording(value, dimension, per_angle_power=0):
        out = original(value, dimension, per_angle_power)
        calls.append((value, dimension, per_angle_power, out))
        return out

    U._string_to_si.cache_clear()
    monkeypatch.setattr(U, "fast_to_si", recording)
    for f in files:
        load_model(f)
    U._string_to_si.cache_clear()
    return calls


def test_bundled_and_test_models_convert_as_with_pint(monkeypatch):
    files = [*bundled_models(), *TEST_MODELS]
    calls = _recorded_calls(monkeypatch, files)
    fast = [c for c in calls if c[3] is not None]
    # the bundled models are plain quantities: (nearly) all on the fast path
    assert len(fast) >= 0.95 * len(calls) and len(calls) > 100, (len(fast), len(calls))
    for value, dimension, power, out in fast:
        assert bits(out) == bits(pint_value(value, dimension, power)), (value, dimension, power)


def test_models_are_equal_with_and_without_the_fast_path(monkeypatch):
    for f in [*bundled_models(), *TEST_MODELS]:
        U._string_to_si.cache_clear()
        fast = load_model(f)
        with monkeypatch.context() as m:
            m.setattr(U, "fast_to_si", lambda *a, **k: None)
            U._string_to_si.cache_clear()
            slow = load_model(f)
        U._string_to_si.cache_clear()
        assert fast == slow, f


NUMBERS = [
    "0", "-0", "+0", "0.0", "-0.0", "1", "-1", "3.2", "0.311", "-0.4", "150", "1500",
    "20", "90", "-30", "5.864e-05", "-2.5e-2", "2.831e00", "1e3", "1E3", "-1e-3", ".5",
    "5.", "-.25", "+7.5", "123456789012345678", "1e300", "1e-300", "0.1", "0.7", "2.5e+1",
    "9.81", "0.0005",
]


@pytest.mark.parametrize("number", NUMBERS)
def test_listed_numbers_convert_as_with_pint(number):
    for (unit, dimension, power) in U.FAST_UNITS:
        for text in (f"{number} {unit}", f"  {number}\t{unit} ", f"{number}  {unit}"):
            out = U.fast_to_si(text, dimension, power)
            assert out is not None, text
            assert bits(out) == bits(pint_value(text, dimension, power)), text


_floats = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e12, max_value=1e12)
_texts = st.one_of(
    _floats.map(repr),
    _floats.map(lambda x: f"{x:.6g}"),
    _floats.map(lambda x: f"{x:e}"),
    st.integers(min_value=-(10**17), max_value=10**17).map(str),
)


@settings(max_examples=300, deadline=None)
@given(number=_texts, key=st.sampled_from(sorted(U.FAST_UNITS)))
def test_generated_quantities_convert_as_with_pint(number, key):
    unit, dimension, power = key
    text = f"{number} {unit}"
    out = U.fast_to_si(text, dimension, power)
    if out is None:  # a form the fast path leaves to pint (e.g. "1e+1000": 4 digits)
        return
    U.check_quantity_text(text)  # what the fast path takes is within the grammar
    assert bits(out) == bits(pint_value(text, dimension, power)), text


@pytest.mark.parametrize(
    "text, dimension",
    [
        ("3.2kg", "mass"),  # no space: pint's business
        ("nan kg", "mass"),
        ("inf m", "length"),
        ("3 kg", "length"),  # the wrong dimension: pint's message
        ("3 kg/m", "mass"),
        ("65", "angle"),
        ("007 m", "length"),
        ("1 mm / deg", "length"),
        ("1 mm\n", "length"),
    ],
)
def test_other_forms_are_left_to_pint(text, dimension):
    assert U.fast_to_si(text, dimension) is None


def test_unknown_forms_still_convert_with_pint():
    assert U.to_si("65", "angle") == 65.0
    assert math.isclose(U.to_si("1 ft", "length"), 0.3048)
    with pytest.raises(U.UnitError, match="expected a length"):
        U.to_si("3 kg", "length")


def test_marker_file_length_factors_are_pints():
    from symbio.motion.formats._common import length_factor

    ureg = U.registry()
    for unit in ("m", "mm", "cm", " mm "):
        assert bits(length_factor(unit)) == bits(float(ureg.Quantity(1.0, unit.strip()).to("m").m))
    assert math.isclose(length_factor("in"), 0.0254)


def test_fast_units_are_spelled_as_the_grammar_allows():
    for unit, _, _ in U.FAST_UNITS:
        assert U._grammar(U._UNIT_PATTERN).fullmatch(unit), unit
        for text in (f"1 {unit}", f" -2.5e-3\t{unit.replace(' ', chr(9))}  "):
            assert U._grammar(U._QUANTITY_PATTERN).fullmatch(text), text
    # bounded and line-bound as the grammar: no newline, no overlong string passes
    for bad in ("mm\n", "1 mm\n", "1\nmm", "1 " + "m" * 200):
        assert U.fast_to_si(bad, "length") is None
        with pytest.raises(U.UnitError):
            (U.check_unit_text if " " not in bad.strip() else U.check_quantity_text)(bad)
