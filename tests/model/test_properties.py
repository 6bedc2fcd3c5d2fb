"""Property tests: a mutated model file gives a clean ModelError or a valid model, never
another exception (and a valid model can be summarised, as `symbio check` does)."""

from __future__ import annotations

import copy
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomlkit
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from symbio.geometry.summary import summary
from symbio.model import Model, ModelError, build_model, loads_model, model_to_document

from ._util import MODELS, UPPER, UPPER_M4SPLIT, UPPER_OI

UPPER_DOC = tomllib.loads(UPPER.read_text(encoding="utf-8"))
OI_DOC = tomllib.loads(UPPER_OI.read_text(encoding="utf-8"))
SPLIT_DOC = tomllib.loads(UPPER_M4SPLIT.read_text(encoding="utf-8"))
UPPER_TEXT = UPPER.read_text(encoding="utf-8")

NAMES = ["S0", "S1", "S2", "S", "E", "m1", "m4", "m42", "x", "mass", "joints", "path", ""]
UNITS = [
    "kg",
    "g",
    "m",
    "mm",
    "cm",
    "deg",
    "rad",
    "s",
    "N",
    "Pa",
    "MPa",
    "mm^2",
    "m^2",
    "kg m^2",
    "m/s^2",
    "mm/deg^3",
    "mm/deg",
    "1/s",
    "%",
    "degC",
    "",
    "xyz",
    "m**-1",
    "1/0",
    "m^(1/2)",
    "kg*",
    ")(",
    "dimensionless",
    "turn",
    "N*m",
]

# --- values --------------------------------------------------------------------------------
scalars = st.one_of(
    st.booleans(),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.sampled_from([0, 1, -1, 2, 10**30, 10**400, -(10**400)]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -2.5, math.inf, -math.inf, math.nan]),
    st.text(max_size=12),
    st.sampled_from(NAMES),
    st.builds(
        lambda x, u: f"{x} {u}", st.floats(allow_nan=False, width=32), st.sampled_from(UNITS)
    ),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4),
        st.dictionaries(st.sampled_from(NAMES + ["at", "body", "type"]), inner, max_size=3),
    ),
    max_leaves=8,
)


# --- walking the document ------------------------------------------------------------------
def slots(node: Any, path: tuple = ()) -> list[tuple]:
    """Every (path to container, key or index) in the document."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((path, k))
            out.extend(slots(v, (*path, k)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((path, i))
            out.extend(slots(v, (*path, i)))
    return out


def get(doc: Any, path: tuple) -> Any:
    for p in path:
        doc = doc[p]
    return doc


NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")


SPECIAL_NUMBERS = [0, -1, 0.0, -1e-308, 1e308, 10**400, -(10**400), 2**63 - 1, 3]
KINDS = ["delete", "duplicate", "retype", "number", "unit", "nest", "rename", "swap"]


def is_leaf(value: Any) -> bool:
    return not isinstance(value, (dict, list))


def mutate(data, doc: dict) -> str:
    """Apply one random mutation to ``doc`` in place; return its kind."""
    kind = data.draw(st.sampled_from(KINDS), label="kind")
    places = slots(doc)
    if kind in ("number", "unit"):  # where a quantity is: numbers and strings
        leaves = [
            (w, k)
            for w, k in places
            if isinstance(get(doc, w)[k], (int, float, str))
            and not isinstance(get(doc, w)[k], bool)
        ]
        places = leaves or places
    elif kind == "retype" and data.draw(st.booleans(), label="leaf?"):
        places = [(w, k) for w, k in places if is_leaf(get(doc, w)[k])] or places
    where, key = data.draw(st.sampled_from(places), label="slot")
    parent = get(doc, where)
    value = parent[key]
    if kind == "delete":
        del parent[key]
    elif kind == "duplicate":
        if isinstance(parent, dict):
            new = data.draw(st.sampled_from(NAMES), label="new name")
            parent[new] = copy.deepcopy(value)
        else:
            parent.insert(key, copy.deepcopy(value))
    elif kind == "retype":
        parent[key] = data.draw(values, label="new value")
    elif kind == "number":
        x = data.draw(
            st.one_of(
                st.sampled_from(SPECIAL_NUMBERS),
                st.floats(allow_nan=False, allow_infinity=False),
                st.integers(min_value=-(10**6), max_value=10**6),
            ),
            label="number",
        )
        if isinstance(value, str) and NUMBER.search(value) and data.draw(st.booleans()):
            parent[key] = NUMBER.sub(repr(x), value, count=1)  # keep the unit
        else:
            parent[key] = x
    elif kind == "unit":
        unit = data.draw(st.one_of(st.sampled_from(UNITS), st.text(max_size=6)), label="unit")
        found = NUMBER.match(value.strip()) if isinstance(value, str) else None
        number = found.group(0) if found else repr(value)
        parent[key] = f"{number} {unit}"
    elif kind == "nest":
        depth = data.draw(st.integers(min_value=1, max_value=40), label="depth")
        for _ in range(depth):
            value = [value] if data.draw(st.booleans(), label="list?") else {"x": value}
        parent[key] = value
    elif kind == "rename":
        if isinstance(parent, dict):
            new = data.draw(
                st.one_of(st.sampled_from(NAMES), st.text(min_size=1, max_size=8)), label="key"
            )
            parent[new] = parent.pop(key)
        else:
            parent.reverse()
    else:  # swap with another slot's value
        w2, k2 = data.draw(st.sampled_from(places), label="other slot")
        try:
            other = get(doc, w2)[k2]
        except (KeyError, IndexError, TypeError):
            return kind
        parent[key] = copy.deepcopy(other)
    return kind


def check_clean(text: str | None, doc: dict | None = None, base_dir=MODELS) -> None:
    """Loading gives a ModelError or a model; a model can be summarised.

    ``text`` is loaded as a file; ``doc`` (for documents that have no TOML text) is
    built directly."""
    models: list[Model] = []
    if doc is not None:
        try:
            models.append(build_model(copy.deepcopy(doc)))
        except ModelError as exc:
            assert exc.message and str(exc)
    if text is not None:
        try:
            models.append(loads_model(text, file="mutated.toml", base_dir=base_dir))
        except ModelError as exc:
            # the file at fault: the mutated one, or a base file it names
            assert exc.file == "mutated.toml" or Path(exc.file).parent == MODELS, str(exc)
            assert exc.message
    for m in models:
        summary(m)
        # a model that loads is valid: its own document loads to an equal model
        assert build_model(model_to_document(m)) == m


def dump(doc: dict) -> str | None:
    try:
        return tomlkit.dumps(doc)
    except Exception:  # a document tomlkit cannot write is not the model's problem
        return None


#: multiply the example counts for a thorough run: SYMBIO_PROPERTY_SCALE=20 pytest …
SCALE = int(os.environ.get("SYMBIO_PROPERTY_SCALE", "1"))

FAST = settings(
    max_examples=300 * SCALE,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@FAST
@given(data=st.data())
def test_mutated_model_documents(data):
    doc = copy.deepcopy(UPPER_DOC)
    n = data.draw(st.integers(min_value=1, max_value=3), label="mutations")
    for _ in range(n):
        if not slots(doc):
            break
        mutate(data, doc)
    text = dump(doc)
    check_clean(text, doc if text is None else None)


@settings(max_examples=100 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_variant_documents(data):
    doc = copy.deepcopy(data.draw(st.sampled_from([OI_DOC, SPLIT_DOC]), label="variant"))
    for _ in range(data.draw(st.integers(min_value=1, max_value=2), label="mutations")):
        mutate(data, doc)
    text = dump(doc)
    assume(text is not None)
    check_clean(text)


EDIT_CHARS = st.sampled_from(list("[]{}=\".,#\n '\\0123456789eE+-_abcSm"))


@settings(max_examples=100 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_mutated_model_text(data):
    text = UPPER_TEXT
    for _ in range(data.draw(st.integers(min_value=1, max_value=4), label="edits")):
        pos = data.draw(st.integers(min_value=0, max_value=len(text)), label="position")
        op = data.draw(st.sampled_from(["insert", "delete", "replace"]), label="op")
        chunk = "".join(data.draw(st.lists(EDIT_CHARS, min_size=1, max_size=4), label="chars"))
        if op == "insert":
            text = text[:pos] + chunk + text[pos:]
        elif op == "delete":
            text = text[:pos] + text[pos + len(chunk) :]
        else:
            text = text[:pos] + chunk + text[pos + len(chunk) :]
    check_clean(text)


@pytest.mark.parametrize("depth", [50, 500, 5000])
def test_deep_nesting_in_text(depth):
    for nested in ("[" * depth + "]" * depth, "{a = " * depth + "1" + " }" * depth):
        check_clean(UPPER_TEXT + f"\nextra = {nested}\n")
        check_clean(UPPER_TEXT.replace('mass = "3.2 kg"', f"mass = {nested}"))


def test_unmutated_documents_are_valid():
    """The generators start from valid models (so the tests above can see valid ones)."""
    assert build_model(copy.deepcopy(UPPER_DOC)).dof == 2
    assert loads_model(dump(UPPER_DOC)).dof == 2
    assert loads_model(dump(OI_DOC), base_dir=MODELS).name == "upper_limb_oi"
    assert loads_model(dump(SPLIT_DOC), base_dir=MODELS).name == "upper_limb_m4split"
