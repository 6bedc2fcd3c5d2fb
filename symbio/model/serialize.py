"""Writing a :class:`~symbio.model.types.Model` back as a document (plain SI numbers), and
the content hash of a model."""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

from symbio.model.types import Model

__all__ = ["content_hash", "model_to_document"]


def _vec(v: tuple[float, float]) -> list[float]:
    return [float(v[0]), float(v[1])]


def model_to_document(model: Model) -> dict[str, Any]:
    """The model as a document in plain SI numbers, which :func:`build_model` reads back
    to an equal model."""
    meta: dict[str, Any] = {"name": model.name}
    if model.title:
        meta["title"] = model.title
    meta["gravity"] = model.gravity
    meta["stress_min"] = model.stress_min
    meta["stress_max"] = model.stress_max
    if model.reference_posture:
        meta["reference_posture"] = dict(model.reference_posture)
    if model.assumptions:
        meta["assumptions"] = list(model.assumptions)
    doc: dict[str, Any] = {
        "model": meta,
        "support": {
            "name": model.support.name,
            "motion": model.support.motion,
            "position": _vec(model.support.position),
            **({"coordinates": list(model.support.coordinates)}
               if model.support.coordinates else {}),
        },
        "segments": {
            s.name: {"mass": s.mass, "length": s.length, "com": _vec(s.com), "inertia": s.inertia}
            for s in model.segments
        },
        "joints": {
            j.name: {
                "parent": j.parent,
                "child": j.child,
                **({"location": {"xi": j.location.xi.to_document(),
                                 "eta": j.location.eta.to_document()}}
                   if j.location is not None else {"at": _vec(j.at)}),
                "range": _vec(j.range),
                **({"coordinates": [_coordinate(c) for c in j.coordinates]}
                   if j.coordinates else {}),
            }
            for j in model.joints
        },
        "muscles": {},
    }
    for m in model.muscles:
        md: dict[str, Any] = {}
        if m.full_name:
            md["full_name"] = m.full_name
        md["pcsa"] = m.pcsa
        if m.stress_min != model.stress_min:
            md["stress_min"] = m.stress_min
        if m.stress_max != model.stress_max:
            md["stress_max"] = m.stress_max
        md["path"] = m.path.to_document()
        if m.physiology is not None:
            md["physiology"] = m.physiology.to_document(m.pcsa * m.stress_max)
        doc["muscles"][m.name] = md
    if model.point_masses:
        doc["point_masses"] = [
            {"body": p.body, "mass": p.mass, "at": _vec(p.at)} for p in model.point_masses
        ]
    if model.markers:
        doc["markers"] = {mk.name: {"body": mk.body, "at": _vec(mk.at)} for mk in model.markers}
    if model.loads:
        doc["loads"] = [
            {"body": ld.body, "at": _vec(ld.at), "force": _vec(ld.force)} for ld in model.loads
        ]
    if model.external_loads:
        doc["external_loads"] = {
            e.name: {"body": e.body, **({"description": e.description} if e.description else {}),
                     **({"applied_to": e.applied_to} if e.applied_to else {})}
            for e in model.external_loads
        }
    if model.tasks:
        doc["tasks"] = {
            t.name: {
                **({"description": t.description} if t.description else {}),
                "angles": {j: list(v) for j, v in t.angles.items()},
                "duration": t.duration,
                "frames": t.frames,
                "rate": t.rate,
            }
            for t in model.tasks
        }
    return doc


def _coordinate(c) -> str | dict[str, Any]:
    if c.sign == 1.0 and c.offset == 0.0:
        return c.name
    return {"name": c.name, "sign": int(c.sign), "offset": c.offset}


def content_hash(model: Model) -> str:
    """SHA-256 of the model's canonical document: equal models give equal hashes,
    whatever units or layout their files used."""

    def canon(x: Any) -> Any:
        if isinstance(x, float):
            return float.hex(x) if math.isfinite(x) else repr(x)
        if isinstance(x, dict):
            return {k: canon(v) for k, v in x.items()}
        if isinstance(x, list):
            return [canon(v) for v in x]
        return x

    doc = model_to_document(model)
    # what Model equality ignores (report posture, assumptions) does not change the hash
    for k in ("reference_posture", "assumptions"):
        doc["model"].pop(k, None)
    doc.pop("tasks", None)
    blob = json.dumps(canon(doc), sort_keys=True, ensure_ascii=True)
    return hashlib.sha256(blob.encode()).hexdigest()
