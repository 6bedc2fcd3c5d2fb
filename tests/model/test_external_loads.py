"""``[external_loads.NAME]`` in model files (issue 16)."""

from __future__ import annotations

import pytest

from symbio.model import ModelError, load_model, model_to_document, set_parameter
from symbio.model.parse import build_model


def test_parse_and_round_trip():
    m = set_parameter(load_model("upper_limb"), "external_loads",
                      {"push": {"body": "S2", "description": "a hand push"}})
    assert [(e.name, e.body, e.description) for e in m.external_loads] == [
        ("push", "S2", "a hand push")]
    again = build_model(model_to_document(m))
    assert again.external_loads == m.external_loads
    assert "external_loads" not in model_to_document(load_model("upper_limb"))


@pytest.mark.parametrize("table, words", [
    ({"push": {"body": "S0"}}, "the support takes no loads"),
    ({"push": {"body": "S3"}}, "unknown segment 'S3'"),
    ({"push": {"body": "S2", "at": [0, 0]}}, "unknown key 'at'"),
    ({"push": {}}, "missing required key 'body'"),
    ({"2push": {"body": "S2"}}, "external load"),
])
def test_bad_entries_name_the_key(table, words):
    with pytest.raises(ModelError, match=words) as exc:
        set_parameter(load_model("upper_limb"), "external_loads", table)
    assert "external_loads." in str(exc.value)
