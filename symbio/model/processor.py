"""Model variants as a chain of operations, in the manner of OpenSim Moco's
``ModelProcessor``: a study declares each variant it compares as operations on a base
model, and a variant file (``base`` + ``[[changes]]``) is exactly such a chain.

>>> from symbio.model import load_model
>>> split = ModelProcessor((SplitMuscle("m4", 2),))
>>> [m.name for m in split(load_model("upper_limb")).muscles][3:5]
['m4a', 'm4b']
>>> split.describe()
'split m4 into 2 (PCSA divide)'
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, ClassVar

from symbio.model.errors import ModelError
from symbio.model.operations import (
    rename,
    replace_path,
    scale_model,
    set_parameter,
    split_muscle,
)
from symbio.model.reader import Table
from symbio.model.types import Model

__all__ = [
    "OPERATIONS",
    "ModelProcessor",
    "Operation",
    "apply_change",
    "Rename",
    "ReplacePath",
    "Scale",
    "SetParameter",
    "SplitMuscle",
    "operation_from_table",
]

#: ``op`` of a variant file's change → operation class
OPERATIONS: dict[str, type[Operation]] = {}


class Operation(ABC):
    """One change of a model (frozen dataclasses); ``op`` names it in variant files."""

    op: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if isinstance(cls.__dict__.get("op"), str):
            OPERATIONS[cls.op] = cls

    @abstractmethod
    def apply(self, model: Model) -> Model:
        """The changed model (a new one; ``model`` is never changed)."""

    @abstractmethod
    def describe(self) -> str:
        """A short description for reports."""

    @classmethod
    @abstractmethod
    def from_table(cls, t: Table) -> Operation:
        """The operation of a ``[[changes]]`` table (its ``op`` already read)."""


@dataclass(frozen=True)
class ReplacePath(Operation):
    """Give ``muscle`` a new path (a path table as in a model file)."""

    muscle: str
    path: dict = field(hash=False)
    op: ClassVar[str] = "replace_path"

    def apply(self, model: Model) -> Model:
        return replace_path(model, self.muscle, self.path)

    def describe(self) -> str:
        return f"{self.path.get('type', '?')} path for {self.muscle}"

    @classmethod
    def from_table(cls, t: Table) -> ReplacePath:
        muscle = t.string("muscle")
        path = t.table("path").data
        t.finish()
        return cls(muscle, path)


@dataclass(frozen=True)
class SplitMuscle(Operation):
    """Split ``muscle`` into ``into`` identical sub-muscles (seed 004 §6.3); ``pcsa``
    "divide", "copy" or fractions (:func:`symbio.model.split_muscle`)."""

    muscle: str
    into: int = 2
    pcsa: Any = "divide"
    names: tuple[str, ...] | None = None
    op: ClassVar[str] = "split"

    def apply(self, model: Model) -> Model:
        names = list(self.names) if isinstance(self.names, tuple) else self.names
        pcsa = list(self.pcsa) if isinstance(self.pcsa, tuple) else self.pcsa
        return split_muscle(model, self.muscle, self.into, pcsa=pcsa, names=names)

    def describe(self) -> str:
        sharing = (
            "fractions " + ", ".join(map(str, self.pcsa))
            if isinstance(self.pcsa, tuple)
            else self.pcsa
        )
        return f"split {self.muscle} into {self.into} (PCSA {sharing})"

    @classmethod
    def from_table(cls, t: Table) -> SplitMuscle:
        muscle = t.string("muscle")
        into = t.integer("into", 2, minimum=2)
        pcsa = t.raw("pcsa", "divide")
        names = t.raw("names", None)
        t.finish()
        pcsa = tuple(pcsa) if isinstance(pcsa, list) else pcsa
        names = tuple(names) if isinstance(names, list) else names
        return cls(muscle, into, pcsa, names)


@dataclass(frozen=True)
class SetParameter(Operation):
    """Override one value by its key path in the model document (units allowed)."""

    key: str
    value: Any
    op: ClassVar[str] = "set"

    def apply(self, model: Model) -> Model:
        try:
            return set_parameter(model, self.key, self.value)
        except ModelError as exc:
            if exc.key == "key":
                raise
            raise ModelError(f"{exc.key}: {exc.message}", key="value") from None

    def describe(self) -> str:
        return f"{self.key} = {self.value}"

    @classmethod
    def from_table(cls, t: Table) -> SetParameter:
        key = t.string("key")
        value = t.raw("value")
        t.finish()
        return cls(key, value)


@dataclass(frozen=True)
class Scale(Operation):
    """Scale to a subject (seed 000): χ_L, χ_m, χ_I (:func:`symbio.model.scale_model`)."""

    length: Any = 1.0
    mass: Any = 1.0
    inertia: Any = None
    op: ClassVar[str] = "scale"

    def apply(self, model: Model) -> Model:
        return scale_model(model, self.length, self.mass, self.inertia)

    def describe(self) -> str:
        return f"scaled (length {self.length}, mass {self.mass})"

    @classmethod
    def from_table(cls, t: Table) -> Scale:
        length = t.raw("length", 1.0)
        mass = t.raw("mass", 1.0)
        inertia = t.raw("inertia", None)
        t.finish()
        return cls(length, mass, inertia)


@dataclass(frozen=True)
class Rename(Operation):
    """The same model under another name."""

    name: str
    op: ClassVar[str] = "rename"

    def apply(self, model: Model) -> Model:
        return rename(model, self.name)

    def describe(self) -> str:
        return f"renamed {self.name}"

    @classmethod
    def from_table(cls, t: Table) -> Rename:
        name = t.string("name")
        t.finish()
        return cls(name)


def operation_from_table(change: Table) -> Operation:
    """The operation of one ``[[changes]]`` table of a variant file."""
    op = change.string("op", choices=tuple(OPERATIONS))
    return OPERATIONS[op].from_table(change)


def apply_change(model: Model, change: Table) -> Model:
    """Apply one ``[[changes]]`` table of a variant file, naming the change in any error."""
    try:
        return operation_from_table(change).apply(model)
    except ModelError as exc:
        if exc.key.startswith(change.path):
            raise
        key = f"{change.path}.{exc.key}" if exc.key else change.path
        raise ModelError(exc.message, key=key) from None


@dataclass(frozen=True)
class ModelProcessor:
    """A chain of operations applied in order to a base model."""

    operations: tuple[Operation, ...] = ()

    def __call__(self, model: Model) -> Model:
        for op in self.operations:
            model = op.apply(model)
        return model

    def then(self, *ops: Operation) -> ModelProcessor:
        """This chain followed by ``ops``."""
        return ModelProcessor(self.operations + ops)

    def describe(self) -> str:
        return "; ".join(op.describe() for op in self.operations) or "the model as it is"
