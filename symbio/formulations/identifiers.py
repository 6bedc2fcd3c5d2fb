"""One identifier per thing: the names of a model's symbols never coincide.

Model names follow the name grammar (:mod:`symbio.model.names`), and every symbol of a
derivation is made from them: kernel parameters (``<muscle>_<joint>_c0``,
:class:`~symbio.geometry.constants.ModelConstants`), coordinates (``phi_<segment>``,
``x_<point>``), their rates (``_d``, ``_dd``), stresses (``sigma_<muscle>``),
multipliers and intermediates. Two SymPy symbols of one name are one symbol, so two model
names that join into one identifier — segments ``phi`` and ``m`` both make ``phi_m``, the
mass of ``phi`` and the angle of ``m`` — would silently merge two quantities.
:func:`check_identifiers` rejects that with a :class:`~symbio.model.ModelError` naming both
keys, before anything is derived (``symbio check`` and every derivation call it).

>>> from symbio.model import load_model
>>> check_identifiers(load_model("upper_limb"))
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from symbio.geometry.constants import parameter_keys
from symbio.model import Model, ModelError

__all__ = ["Identifier", "check_identifiers", "check_unique"]

#: (identifier, model key it is made from, what it is)
Identifier = tuple[str, str, str]


def parameter_identifiers(model: Model) -> list[Identifier]:
    """The kernel parameters of ``model`` (their names are unique: ModelConstants checks)."""
    return [(name, key, "kernel parameter") for name, key in parameter_keys(model).items()]


def check_unique(model: Model, items: Iterable[Identifier], where: str = "") -> None:
    """A :class:`ModelError` for the first identifier made twice among ``items``."""
    seen: dict[str, Identifier] = {}
    for item in items:
        name, key, what = item
        if name in seen:
            _, key0, what0 = seen[name]
            first = f"'{key0}' ({what0})" if key0 else what0
            second = f"'{key}' ({what})" if key else what
            in_set = f" in the {where} equations" if where else ""
            raise ModelError(
                f"{first} and {second} both make the identifier '{name}'{in_set}; "
                "rename one of the names they are made of",
                key=key or key0,
                file=model.source,
            )
        seen[name] = item


def check_identifiers(model: Model, sets: Sequence[str] | None = None) -> None:
    """Check that no two things of ``model`` make one identifier, in each coordinate set
    (``sets``: names or aliases; default every set): the kernel parameters, shared by all
    sets, and each set's own symbols (:meth:`~symbio.formulations.base.Formulation.
    identifiers`)."""
    from symbio.formulations import formulation, names  # the registry imports this module

    params = parameter_identifiers(model)
    for name in sets if sets is not None else names():
        form = formulation(name, model)
        check_unique(model, [*params, *form.identifiers()], form.name)
