"""Verdicts are computed from numbers by stated criteria: each rule on its own, premises,
and values that could not be measured (never 'contradicted' for want of a number)."""

from __future__ import annotations

import math

import pytest

from symbio.studies.criteria import (
    THRESHOLDS,
    Above,
    AllOf,
    And,
    Below,
    Criterion,
    NonZero,
    Premise,
    Restated,
    Tiered,
    Zero,
)


def verdict(rule, values, premise=None):
    return Criterion("§t", "claim", "evidence", rule, premise).judge(values).verdict


def test_thresholds_are_one_table():
    assert THRESHOLDS["equal"].value == 1e-6 and THRESHOLDS["sensitive"].value == 0.05
    for t in THRESHOLDS.values():
        assert t.unit and t.meaning


@pytest.mark.parametrize(
    ("rule", "values", "expect"),
    [
        (Below("d", "equal"), {"d": 5e-7}, "supported"),
        (Below("d", "equal"), {"d": 2e-6}, "contradicted"),
        (Above("d", "sensitive"), {"d": 0.06}, "supported"),
        (Above("d", "sensitive"), {"d": 0.05}, "contradicted"),
        (NonZero("n"), {"n": 3}, "supported"),
        (Zero("n"), {"n": 3}, "contradicted"),
        (And((NonZero("a"), Zero("b"))), {"a": 1, "b": 0}, "supported"),
        (And((NonZero("a"), Zero("b"))), {"a": 1, "b": 1}, "contradicted"),
        (AllOf("k", "n"), {"k": 10, "n": 10}, "supported"),
        (AllOf("k", "n"), {"k": 4, "n": 10}, "partly supported"),
        (AllOf("k", "n"), {"k": 0, "n": 10}, "contradicted"),
        (Tiered(NonZero("a"), NonZero("b")), {"a": 0, "b": 2}, "partly supported"),
        (Tiered(NonZero("a"), NonZero("b")), {"a": 0, "b": 0}, "contradicted"),
    ],
)
def test_rules(rule, values, expect):
    assert verdict(rule, values) == expect


def test_unmeasured_values_are_not_tested():
    v = verdict(Below("d", "equal"), {"d": math.nan})
    assert v.startswith("not tested on this task") and "d could not be measured" in v
    assert verdict(AllOf("k", "n"), {"k": math.nan, "n": 10}).startswith("not tested")


def test_premise_gives_its_computed_reason():
    c = Criterion(
        "§t",
        "claim on {joint}",
        "{n:.0f} frames",
        NonZero("n"),
        Premise(NonZero("demand"), "{joint} needs no extensor torque on any of {frames:.0f}"),
    )
    out = c.judge({"n": 0, "demand": 0, "frames": 90}, {"joint": "E"})
    assert out.verdict == "not tested on this task: E needs no extensor torque on any of 90"
    assert out.claim == "claim on E" and out.evidence == "0 frames"
    assert c.judge({"n": 0, "demand": 4, "frames": 90}, {"joint": "E"}).verdict == "contradicted"
    assert "premise demand > 0" in out.criterion


def test_restated_keeps_number_and_verdict():
    first = Criterion("§6", "a", "x = {x}", NonZero("x"), key="a").judge({"x": 1})
    other = Criterion("§6", "b", "y", NonZero("y"), key="b").judge({"y": 0})
    c = Restated("§7", "a", "the same, in §7's words", also=("b", "and b")).conclude(
        [other, first]  # by key, not by position
    )
    assert (c.section, c.verdict) == ("§7", "supported")
    assert c.evidence == "x = 1; and b: contradicted"
