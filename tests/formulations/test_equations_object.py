"""The Equations object itself: printing or comparing one derives nothing."""

from __future__ import annotations

import pytest

from symbio.formulations import derive, names
from symbio.formulations.base import Lazy
from symbio.model import load_model

MODEL = load_model("upper_limb")


def _lazy_fields(eq) -> list[str]:
    return [k for k, v in vars(eq).items() if type(v) is Lazy]


@pytest.mark.parametrize("coords", names())
def test_repr_and_equality_make_no_lazy_form(coords):
    eq = derive(MODEL, coords)
    lazy = _lazy_fields(eq)
    text = repr(eq)
    assert text.startswith(f"<{type(eq).__name__}: upper_limb in {eq.name} coordinates")
    assert len(text) < 200 and "\n" not in text
    assert eq == eq and eq != derive(MODEL, coords)  # identity, not a field-by-field walk
    assert _lazy_fields(eq) == lazy  # nothing was derived
    if lazy:  # the lazy forms are still there to be read
        getattr(eq, lazy[0])
        assert lazy[0] not in _lazy_fields(eq)
