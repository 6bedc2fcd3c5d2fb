"""Verdicts computed from numbers: every threshold in one table, every rule a stated
criterion, and a premise that must hold before a claim is judged
(../shared/DESIGN.md, "Verdicts").

A study measures named values (``values``); each of its criteria tests some of them with
a rule against a threshold of :data:`THRESHOLDS`. Where the premise does not hold (the
task cannot test the claim), the verdict is "not tested on this task" with the computed
reason — never "contradicted".

>>> c = Criterion("§x", "forces agree", "{d:.2g} × F_max", Below("d", "equal"))
>>> c.judge({"d": 3e-9}).verdict, c.judge({"d": 0.2}).verdict
('supported', 'contradicted')
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass

__all__ = [
    "THRESHOLDS",
    "VERDICTS",
    "AllOf",
    "Above",
    "And",
    "Below",
    "Conclusion",
    "Criterion",
    "NonZero",
    "Premise",
    "Restated",
    "Threshold",
    "Tiered",
    "Zero",
]

SUPPORTED, PARTLY, CONTRADICTED, NOT_TESTED = (
    "supported",
    "partly supported",
    "contradicted",
    "not tested on this task",
)
VERDICTS = (SUPPORTED, PARTLY, CONTRADICTED, NOT_TESTED)


@dataclass(frozen=True)
class Threshold:
    """A number a verdict compares with, what it measures and its unit."""

    value: float
    unit: str
    meaning: str


#: every threshold of every verdict, in one place (report.md prints this table)
THRESHOLDS: dict[str, Threshold] = {
    "equal": Threshold(1e-6, "× F_max", "two force histories (or reactions) are called equal"),
    "practically_equal": Threshold(
        0.01,
        "× F_max",
        "two independent pipelines' force histories are called practically equivalent "
        "(a difference below the resolution of a force plot such as Fig. 10)",
    ),
    "sensitive": Threshold(
        0.05, "× F_max", "a force change counts as 'very' / 'considerably' sensitive"
    ),
    "steady_reaction": Threshold(
        0.1,
        "× the reaction's local magnitude",
        "a joint reaction 'does not change considerably' across costs: its largest spread "
        "over the costs on any frame, relative to its largest magnitude on that frame",
    ),
    "reaction_floor": Threshold(
        0.1,
        "× the reaction's peak",
        "frames where a reaction is smaller than this are left out of its relative spread",
    ),
    "lost_lever": Threshold(
        5e-3,
        "m",
        "a path has (all but) lost its lever about a joint (|moment arm| below this; the "
        "elbow's muscles have 20–50 mm)",
    ),
    "free_weight": Threshold(
        1e-3,
        "× the largest cost weight",
        "a cost leaves a muscle's force (nearly) undetermined where its weight is below this "
        "and the equations let it trade force with other such muscles (the power cost near "
        "rest)",
    ),
    "active": Threshold(
        1e-3, "× (σ_max − σ_min) above σ_min", "a muscle counts as recruited (active); with "
        "Hill-type muscles, its activation above a_min by this × (1 − a_min)"
    ),
    "similar_share": Threshold(
        0.5,
        "of the increase",
        "the muscles with a similar role take up 'the reduced effort' when they take more "
        "than this share of the other muscles' total force increase",
    ),
}


def threshold(name: str) -> float:
    return THRESHOLDS[name].value


class Rule(ABC):
    """A test of measured values."""

    @abstractmethod
    def holds(self, values: Mapping[str, float]) -> bool: ...

    @abstractmethod
    def describe(self) -> str: ...

    def metrics(self) -> tuple[str, ...]:
        """The values the rule reads."""
        return (self.metric,)  # type: ignore[attr-defined]


def _finite(values: Mapping[str, float], key: str) -> float:
    v = float(values[key])
    return v if math.isfinite(v) else math.nan


@dataclass(frozen=True)
class Below(Rule):
    """``values[metric]`` < threshold."""

    metric: str
    threshold: str

    def holds(self, values):
        return _finite(values, self.metric) < threshold(self.threshold)

    def describe(self) -> str:
        t = THRESHOLDS[self.threshold]
        return f"{self.metric} < {t.value:g} {t.unit} ({self.threshold})"


@dataclass(frozen=True)
class Above(Rule):
    """``values[metric]`` > threshold."""

    metric: str
    threshold: str

    def holds(self, values):
        return _finite(values, self.metric) > threshold(self.threshold)

    def describe(self) -> str:
        t = THRESHOLDS[self.threshold]
        return f"{self.metric} > {t.value:g} {t.unit} ({self.threshold})"


@dataclass(frozen=True)
class NonZero(Rule):
    """``values[metric]`` > 0 (a count)."""

    metric: str

    def holds(self, values):
        return _finite(values, self.metric) > 0

    def describe(self) -> str:
        return f"{self.metric} > 0"


@dataclass(frozen=True)
class Zero(Rule):
    """``values[metric]`` == 0 (a count)."""

    metric: str

    def holds(self, values):
        return _finite(values, self.metric) == 0

    def describe(self) -> str:
        return f"{self.metric} = 0"


@dataclass(frozen=True)
class And(Rule):
    """Every rule holds."""

    rules: tuple[Rule, ...]

    def holds(self, values):
        return all(r.holds(values) for r in self.rules)

    def describe(self) -> str:
        return " and ".join(r.describe() for r in self.rules)

    def metrics(self) -> tuple[str, ...]:
        return tuple(m for r in self.rules for m in r.metrics())


@dataclass(frozen=True)
class AllOf:
    """A count out of a total: supported when all, partly when some, contradicted when
    none."""

    count: str
    total: str

    def verdict(self, values) -> str:
        n, total = _finite(values, self.count), _finite(values, self.total)
        if total > 0 and n == total:
            return SUPPORTED
        return PARTLY if n > 0 else CONTRADICTED

    def describe(self) -> str:
        return f"all {self.total} ({self.count} = {self.total}); some: partly"

    def metrics(self) -> tuple[str, ...]:
        return (self.count, self.total)


@dataclass(frozen=True)
class Tiered:
    """Supported when ``supported`` holds, partly when ``partly`` holds, else contradicted."""

    supported: Rule
    partly: Rule | None = None

    def verdict(self, values) -> str:
        if self.supported.holds(values):
            return SUPPORTED
        if self.partly is not None and self.partly.holds(values):
            return PARTLY
        return CONTRADICTED

    def describe(self) -> str:
        text = self.supported.describe()
        return text + (f"; partly: {self.partly.describe()}" if self.partly else "")

    def metrics(self) -> tuple[str, ...]:
        return self.supported.metrics() + (self.partly.metrics() if self.partly else ())


@dataclass(frozen=True)
class Premise:
    """What the task must show before a claim can be judged; ``reason`` (a format string
    over the values) says why it could not when the rule fails."""

    rule: Rule
    reason: str


@dataclass
class Conclusion:
    """One of the paper's conclusions beside the number that supports or contradicts it."""

    section: str
    claim: str
    evidence: str
    verdict: str
    criterion: str = ""
    key: str = ""

    def line(self) -> str:
        """The conclusion as one Markdown table row."""
        from symbio.studies.tables import md_cell

        cells = [self.section, self.claim, self.evidence, f"**{self.verdict}**"]
        return "| " + " | ".join(md_cell(c) for c in cells) + " |"


@dataclass(frozen=True)
class Criterion:
    """A claim of the paper, the evidence shown beside it (a format string over the
    study's values and context), the rule that decides it and its premise; ``key`` names
    it (for :class:`Restated`)."""

    section: str
    claim: str
    evidence: str
    rule: Rule | AllOf | Tiered
    premise: Premise | None = None
    key: str = ""

    def judge(
        self, values: Mapping[str, float], context: Mapping[str, object] | None = None
    ) -> Conclusion:
        """The conclusion on these values (and the text quoted from ``context``)."""
        fields = {**(context or {}), **values}
        claim = self.claim.format(**fields)
        evidence = self.evidence.format(**fields)
        if self.premise is not None and not self.premise.rule.holds(values):
            reason = self.premise.reason.format(**fields)
            verdict = f"{NOT_TESTED}: {reason}"
            return Conclusion(self.section, claim, evidence, verdict, self.describe(), self.key)
        unmeasured = [m for m in self.rule.metrics() if not math.isfinite(float(values[m]))]
        if unmeasured:  # nothing to judge: never "contradicted" for want of a number
            verdict = f"{NOT_TESTED}: {', '.join(unmeasured)} could not be measured"
            return Conclusion(self.section, claim, evidence, verdict, self.describe(), self.key)
        if isinstance(self.rule, (AllOf, Tiered)):
            verdict = self.rule.verdict(values)
        else:
            verdict = SUPPORTED if self.rule.holds(values) else CONTRADICTED
        return Conclusion(self.section, claim, evidence, verdict, self.describe(), self.key)

    def describe(self) -> str:
        text = self.rule.describe()
        if self.premise is not None:
            text = f"premise {self.premise.rule.describe()}; " + text
        return text


@dataclass(frozen=True)
class Restated:
    """A conclusion (the paper's §7) that restates the conclusion of criterion ``of`` (its
    key) of the same study in other words: the same evidence, verdict and criterion;
    ``also`` = (key, label) appends the verdict of another of its conclusions."""

    section: str
    of: str
    claim: str
    also: tuple[str, str] | None = None

    def conclude(self, conclusions: list[Conclusion]) -> Conclusion:
        by_key = {c.key: c for c in conclusions if c.key}
        c = by_key[self.of]
        evidence = c.evidence
        if self.also is not None:
            k, label = self.also
            evidence += f"; {label}: {by_key[k].verdict}"
        return Conclusion(self.section, self.claim, evidence, c.verdict, c.criterion, self.key)

    @property
    def key(self) -> str:
        return f"{self.section}:{self.of}"
