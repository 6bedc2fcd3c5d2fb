"""Operations on a loaded model that the sensitivity studies need.

Each returns a new :class:`~symbio.model.types.Model`; the input is never changed.
They work through the model's SI document, so the result is validated exactly like a
model file, and a model file can name a base and a list of these changes (a variant)::

    base = "upper_limb.toml"
    [model]
    name = "upper_limb_m4_split"
    [[changes]]
    op = "split"          # split_muscle
    muscle = "m4"
    into = 2
    pcsa = "divide"

Operations (``op``): ``replace_path`` (muscle, path), ``split`` (muscle, into, pcsa,
names), ``set`` (key, value), ``scale`` (length, mass, inertia, segments), ``rename``
(name).
"""

from __future__ import annotations

import copy
import math
from typing import Any, Literal

from symbio.model.errors import ModelError, did_you_mean
from symbio.model.names import check_name
from symbio.model.parse import build_model
from symbio.model.serialize import model_to_document
from symbio.model.types import Model
from symbio.model.units import shown


def _rebuild(model: Model, doc: dict[str, Any]) -> Model:
    return build_model(doc, source=model.source)


def _require_muscle(model: Model, muscle: str, key: str = "muscle") -> None:
    names = [m.name for m in model.muscles]
    if muscle not in names:
        raise ModelError(
            f"no muscle '{muscle}' in model '{model.name}'{did_you_mean(muscle, names)}; "
            f"it has {', '.join(names) or 'none'}",
            key=key,
        )


def replace_path(model: Model, muscle: str, path: dict[str, Any]) -> Model:
    """Give ``muscle`` a new path model: ``path`` is a path table as in a model file
    (``type = "points"`` with origin/via/insertion, or ``type = "effective"``).

    >>> from symbio.model import load_model
    >>> m = load_model("upper_limb")
    >>> oi = replace_path(m, "m6", {"type": "points",
    ...     "origin": {"body": "S1", "at": ["150 mm", "0 mm"]},
    ...     "insertion": {"body": "S2", "at": ["-25 mm", "0 mm"]}})
    >>> oi.muscle("m6").path.type
    'points'
    """
    _require_muscle(model, muscle)
    doc = model_to_document(model)
    doc["muscles"][muscle]["path"] = copy.deepcopy(path)
    try:
        return _rebuild(model, doc)
    except ModelError as exc:
        prefix = f"muscles.{muscle}.path"
        key = "path" + exc.key[len(prefix) :] if exc.key.startswith(prefix) else exc.key
        raise ModelError(exc.message, key=key) from None


PcsaSharing = Literal["divide", "copy"]

#: the most sub-muscles one muscle may be split into (a guard against typos like 2000000)
MAX_SPLIT = 1000


def split_muscle(
    model: Model,
    muscle: str,
    into: int = 2,
    *,
    pcsa: PcsaSharing | list[float] = "divide",
    names: list[str] | None = None,
) -> Model:
    """Split ``muscle`` into ``into`` identical sub-muscles with the same path (seed 004,
    §6.3: m4 into two; the 9-muscle model).

    How the PCSA A is shared is a choice:

    - ``"divide"`` (default): each sub-muscle gets A/k, so the total PCSA — and the
      force at equal stress, F = Σ (A/k) σ — is unchanged;
    - ``"copy"``: each sub-muscle keeps the full A (k times the original capacity);
    - a list of k positive fractions summing to 1: sub-muscle i gets fᵢ A.

    A Hill unit's F₀ is shared the same way (its other parameters are copied).

    Sub-muscles are named ``<muscle>a``, ``<muscle>b``, … unless ``names`` is given, and
    take the original's place in the muscle order.
    """
    _require_muscle(model, muscle)
    if isinstance(into, bool) or not isinstance(into, int) or not 2 <= into <= MAX_SPLIT:
        raise ModelError(
            f"expected an integer ≥ 2 (and ≤ {MAX_SPLIT}) sub-muscles, got {into!r}", key="into"
        )
    given = names is not None
    if names is None:
        if into > 26:
            names = [f"{muscle}_{i + 1}" for i in range(into)]
        else:
            names = [f"{muscle}{chr(ord('a') + i)}" for i in range(into)]
    if (
        not isinstance(names, list)
        or not all(isinstance(n, str) and n.strip() for n in names)
        or len(names) != into
        or len(set(names)) != into
    ):
        raise ModelError(f"expected {into} distinct names, got {names!r}", key="names")
    for i, n in enumerate(names):
        check_name(n, f"names[{i}]" if given else "muscle", "sub-muscle")
    if isinstance(pcsa, str):
        if pcsa not in ("divide", "copy"):
            raise ModelError(
                f"expected 'divide', 'copy' or a list of fractions, got {pcsa!r}"
                + did_you_mean(pcsa, ["divide", "copy"]),
                key="pcsa",
            )
        fractions = [1.0 / into] * into if pcsa == "divide" else [1.0] * into
    else:
        if not isinstance(pcsa, (list, tuple)) or any(
            isinstance(f, bool) or not isinstance(f, (int, float)) for f in pcsa
        ):
            raise ModelError(
                f"expected 'divide', 'copy' or a list of {into} fractions, got {pcsa!r}",
                key="pcsa",
            )
        fractions = [float(f) for f in pcsa]
        if (
            len(fractions) != into
            or any(not (f > 0) for f in fractions)
            or not math.isclose(sum(fractions), 1.0, rel_tol=1e-9)
        ):
            raise ModelError(
                f"expected {into} positive fractions summing to 1, got {pcsa!r}", key="pcsa"
            )
    taken = set(model.body_names) | {m.name for m in model.muscles if m.name != muscle}
    for n in names:
        if n in taken:
            raise ModelError(f"sub-muscle name '{n}' is already used in the model", key="names")
    doc = model_to_document(model)
    muscles: dict[str, Any] = {}
    for name, table in doc["muscles"].items():
        if name != muscle:
            muscles[name] = table
            continue
        for n, f in zip(names, fractions, strict=True):
            sub = copy.deepcopy(table)
            sub["pcsa"] = table["pcsa"] * f
            if "max_isometric_force" in sub.get("physiology", {}):  # F₀ shares like A
                sub["physiology"]["max_isometric_force"] *= f
            label = table.get("full_name") or muscle
            sub["full_name"] = f"{label} (sub-muscle {n} of {muscle})"
            muscles[n] = sub
    doc["muscles"] = muscles
    return _rebuild(model, doc)


def _get_parent(doc: dict[str, Any], key: str) -> tuple[Any, str | int]:
    """The container holding dotted ``key`` (``a.b[1].c``) in ``doc``, and the last step."""
    steps: list[str | int] = []
    for part in key.split("."):
        if not part:
            raise ModelError(f"malformed key path {key!r}", key="key")
        name, *indices = part.replace("]", "").split("[")
        steps.append(name)
        for i in indices:
            if not i.isdigit():
                raise ModelError(f"malformed index in key path {key!r}", key="key")
            steps.append(int(i))
    node: Any = doc
    walked = ""
    for step in steps[:-1]:
        walked = (
            f"{walked}[{step}]"
            if isinstance(step, int)
            else (f"{walked}.{step}" if walked else step)
        )
        if isinstance(step, int):
            ok = isinstance(node, list) and step < len(node)
        else:
            ok = isinstance(node, dict) and step in node
        if not ok:
            choices = list(node) if isinstance(node, dict) else []
            raise ModelError(
                f"the model has no '{walked}'{did_you_mean(str(step), choices)}", key="key"
            )
        node = node[step]
    return node, steps[-1]


def set_parameter(model: Model, key: str, value: Any) -> Model:
    """Override one value by its key path in the model document, e.g.
    ``set_parameter(m, "segments.S1.mass", "3.3 kg")`` or
    ``set_parameter(m, "muscles.m4.path.joints.E.moment_arm.coefficients[3]", -0.058)``.
    Values may carry units; the result is validated like a model file."""
    doc = model_to_document(model)
    parent, last = _get_parent(doc, key)
    if isinstance(last, int):
        if not isinstance(parent, list) or last >= len(parent):
            raise ModelError(f"the model has no '{key}'", key="key")
    elif not isinstance(parent, dict):
        raise ModelError(f"the model has no '{key}'", key="key")
    elif last not in parent and not _may_add(key):
        choices = list(parent)
        raise ModelError(f"the model has no '{key}'{did_you_mean(last, choices)}", key="key")
    parent[last] = copy.deepcopy(value)
    return _rebuild(model, doc)


def _may_add(key: str) -> bool:
    # optional keys that the SI document omits when they take their default
    return key.split(".")[-1] in ("stress_min", "stress_max", "full_name", "title",
                                  "physiology", "l0", "coordinates", "external_loads")


def scale_model(
    model: Model,
    length: float | dict[str, float] = 1.0,
    mass: float | dict[str, float] = 1.0,
    inertia: float | dict[str, float] | None = None,
) -> Model:
    """Scale a model to a subject with the factors of seed 000 (§ databases and scaling
    factors): χ_L = L/L₅₀, χ_m = m/m₅₀ and, unless given, χ_I = χ_m · χ_L².

    Each factor is one number for every segment or a mapping segment → factor (missing
    segments keep 1). χ_L of a body scales its length, centre of mass, joint locations,
    muscle points and point-mass/load positions on it, and the moment arms of the joints
    where it is the child; χ_m scales its mass and point masses on it. The support keeps
    its geometry unless ``length`` is a single number. PCSA is not changed. A Hill unit's
    optimal fibre and tendon slack lengths scale with the geometric mean of χ_L of its
    origin's and insertion's bodies (OpenSim scales them with the musculotendon length; one
    factor for the whole model is the same either way). Factors that leave an effective
    origin inside its (scaled) moment arm are rejected like a model file.
    """

    segs = [s.name for s in model.segments]

    def factor(spec: float | dict[str, float] | None, body: str, what: str) -> float:
        if spec is None:
            return 1.0
        if isinstance(spec, dict):
            for k in spec:
                if k not in segs:
                    raise ModelError(
                        f"unknown segment '{k}'{did_you_mean(k, segs)}", key=f"{what}.{k}"
                    )
            f = spec.get(body, 1.0)
        else:
            f = spec
        if isinstance(f, bool) or not isinstance(f, (int, float)):
            raise ModelError(f"expected a positive scale factor, got {f!r}", key=what)
        if not (f > 0 and math.isfinite(f)):
            raise ModelError(f"expected a positive scale factor, got {shown(f)}", key=what)
        return float(f)

    support = model.support.name

    def chi_l(body: str) -> float:
        if body == support and isinstance(length, dict):
            return 1.0
        return factor(length, body, "length")

    def chi_m(body: str) -> float:
        return factor(mass, body, "mass")

    def chi_i(body: str) -> float:
        if inertia is None:
            f = chi_m(body) * chi_l(body) * chi_l(body)  # `**` raises on overflow
            if not math.isfinite(f) or f <= 0:
                raise ModelError(
                    f"the inertia factor χ_m·χ_L² of '{body}' is {f!r}; give it explicitly",
                    key="inertia",
                )
            return f
        return factor(inertia, body, "inertia")

    for name in segs:  # validate every factor once, even for unused keys
        chi_l(name), chi_m(name), chi_i(name)

    doc = model_to_document(model)

    def sc(v: list[float], f: float) -> list[float]:
        return [v[0] * f, v[1] * f]

    if not isinstance(length, dict):
        doc["support"]["position"] = sc(doc["support"]["position"], chi_l(support))
    for name, s in doc["segments"].items():
        s["length"] *= chi_l(name)
        s["com"] = sc(s["com"], chi_l(name))
        s["mass"] *= chi_m(name)
        s["inertia"] *= chi_i(name)
    for j in doc["joints"].values():
        if "location" in j:  # a moving centre: its functions' values scale (θ does not)
            f = chi_l(j["parent"])
            for axis in ("xi", "eta"):
                v = j["location"][axis]
                j["location"][axis] = (v * f if isinstance(v, (int, float)) else
                                       {"theta": v["theta"], "value": [y * f for y in v["value"]]})
        else:
            j["at"] = sc(j["at"], chi_l(j["parent"]))
    for mu in model.muscles:
        doc["muscles"][mu.name]["path"] = mu.path.scaled(chi_l, model).to_document()
        unit = doc["muscles"][mu.name].get("physiology")
        if unit is not None:  # fibre and tendon with the bodies the unit spans
            f = math.sqrt(chi_l(mu.path.origin_body) * chi_l(mu.path.insertion_body))
            unit["optimal_fiber_length"] *= f
            unit["tendon_slack_length"] *= f
    for p in doc.get("point_masses", []):
        p["at"] = sc(p["at"], chi_l(p["body"]))
        p["mass"] *= chi_m(p["body"])
    for ld in doc.get("loads", []):
        ld["at"] = sc(ld["at"], chi_l(ld["body"]))
    for mk in doc.get("markers", {}).values():
        mk["at"] = sc(mk["at"], chi_l(mk["body"]))
    return _rebuild(model, doc)


def rename(model: Model, name: str) -> Model:
    """The same model under another name."""
    doc = model_to_document(model)
    doc["model"]["name"] = name
    return _rebuild(model, doc)
