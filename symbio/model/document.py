"""Reading a TOML document into a :class:`~symbio.model.types.Model`, and back.

The file format (see the bundled symbio/models/upper_limb.toml for a commented example)::

    [model]      name, title, gravity, stress_min, stress_max, reference_posture, assumptions
    [support]    name, motion = "fixed" | "prescribed", position = [x, y]
    [segments.NAME]            mass, length, com = [ξ, η], inertia
    [joints.NAME]              parent, child, at = [ξ, η] (on the parent)
    [muscles.NAME]             pcsa, full_name, stress_min, stress_max
    [muscles.NAME.path]        type = "points":    origin, via = [...], insertion  ({body, at})
                               type = "effective": origin = {body, at}, insertion = {body},
                                                   joints.J = {action, moment_arm}
    [[point_masses]]           body, mass, at
    [[loads]]                  body, at, force = [Fx, Fy]
    [markers]                  NAME = {body, at}  (default: one per joint centre, named
                               after the joint, and one per leaf segment end, "<seg>_end")

A variant file instead holds ``base = "other.toml"``, an optional ``[model]`` table
(name, title, assumptions) and ``[[changes]]`` (see :mod:`symbio.model.operations`).

Quantities are numbers in SI or strings with units ("150 mm^2", "0.75 MPa").
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

from symbio.model.errors import ModelError, did_you_mean
from symbio.model.reader import Table, check_quantity
from symbio.model.types import (
    ACTIONS,
    ANGLE_VARIABLES,
    ConstantMomentArm,
    EffectivePath,
    Joint,
    JointCrossing,
    Load,
    Marker,
    Model,
    MomentArm,
    Muscle,
    Point,
    PointMass,
    PointsPath,
    PolynomialMomentArm,
    Segment,
    Support,
)


# ---------------------------------------------------------------------------------------
# document → model
# ---------------------------------------------------------------------------------------
def build_model(doc: dict[str, Any], *, source: str | None = None) -> Model:
    """Validate a parsed document and build the :class:`Model`.

    Raises :class:`ModelError` (without file or line; :func:`symbio.model.load_model`
    adds them) for anything malformed.
    """
    root = Table(doc)
    meta = root.table("model", {})
    name = meta.string("name", "model")
    if not name.strip():
        raise meta.error("name", "expected a non-empty model name")
    title = meta.string("title", "")
    gravity = meta.quantity("gravity", "acceleration", 9.81, nonnegative=True)
    stress_min = meta.quantity("stress_min", "stress", 0.0, nonnegative=True)
    stress_max = meta.quantity("stress_max", "stress", 1.0e6, positive=True)
    if stress_min > stress_max:
        raise meta.error(
            "stress_min", f"σ_min = {stress_min:g} Pa exceeds σ_max = {stress_max:g} Pa"
        )
    assumptions = tuple(_strings(meta, "assumptions"))
    posture_table = meta.table("reference_posture", {})

    support = _support(root.table("support"))
    segments = _segments(root.table("segments"), support)
    joints = _joints(root.table("joints"), support, segments)
    segments = _topological(segments, joints, support, root.key("joints"))
    seg_names = [s.name for s in segments]

    shell = Model(
        name=name,
        support=support,
        segments=tuple(segments),
        joints=tuple(joints),
        muscles=(),
        gravity=gravity,
    )
    muscles = _muscles(root.table("muscles", {}), shell, stress_min, stress_max)
    point_masses = _point_masses(root, "point_masses", seg_names)
    loads = _loads(root, "loads", seg_names)
    markers = _markers(root.table("markers", {}), shell)

    posture: dict[str, float] = {}
    joint_names = [j.name for j in joints]
    for jname in list(posture_table.data):
        if jname not in joint_names:
            raise posture_table.error(
                jname, f"unknown joint '{jname}'{did_you_mean(jname, joint_names)}"
            )
        posture[jname] = posture_table.quantity(jname, "angle")
    posture_table.finish()
    for jname in joint_names:
        posture.setdefault(jname, 0.0)

    meta.finish()
    root.finish()
    return Model(
        name=name,
        title=title,
        support=support,
        segments=tuple(segments),
        joints=tuple(joints),
        muscles=tuple(muscles),
        gravity=gravity,
        point_masses=tuple(point_masses),
        loads=tuple(loads),
        reference_posture=posture,
        stress_min=stress_min,
        stress_max=stress_max,
        markers=markers,
        source=source,
        assumptions=assumptions,
    )


def _strings(t: Table, name: str) -> list[str]:
    items = t.array(name, [])
    for i, s in enumerate(items):
        if not isinstance(s, str):
            raise ModelError("expected a string", key=f"{t.key(name)}[{i}]")
    return items


def _support(t: Table) -> Support:
    name = t.string("name", "S0")
    motion = t.string("motion", "fixed", choices=("fixed", "prescribed"))
    position = t.vector("position", "length", [0.0, 0.0])
    t.finish()
    return Support(name=name, motion=motion, position=position)  # type: ignore[arg-type]


def _segments(t: Table, support: Support) -> list[Segment]:
    if not t.data:
        raise ModelError("expected at least one segment", key=t.path)
    out = []
    for name in list(t.data):
        s = t.table(name)
        if name == support.name:
            raise ModelError(
                f"duplicate body name '{name}': it is already the support's name", key=s.path
            )
        seg = Segment(
            name=name,
            mass=s.quantity("mass", "mass", positive=True),
            length=s.quantity("length", "length", positive=True),
            com=s.vector("com", "length"),
            inertia=s.quantity("inertia", "inertia", positive=True),
        )
        s.finish()
        out.append(seg)
    return out


def _joints(t: Table, support: Support, segments: list[Segment]) -> list[Joint]:
    seg_names = [s.name for s in segments]
    bodies = [support.name, *seg_names]
    out: list[Joint] = []
    children: dict[str, str] = {}
    for name in list(t.data):
        j = t.table(name)
        parent = j.string("parent")
        if parent not in bodies:
            raise j.error("parent", f"unknown body '{parent}'{did_you_mean(parent, bodies)}")
        child = j.string("child")
        if child not in seg_names:
            hint = (
                " (the support cannot be a child)"
                if child == support.name
                else did_you_mean(child, seg_names)
            )
            raise j.error("child", f"unknown segment '{child}'{hint}")
        if child == parent:
            raise j.error("child", f"a joint cannot connect '{child}' to itself")
        if child in children:
            raise j.error(
                "child",
                f"segment '{child}' already has parent joint '{children[child]}'; "
                "a tree gives each segment exactly one",
            )
        children[child] = name
        if parent == support.name:
            default = [0.0, 0.0]
        else:
            default = [next(s.length for s in segments if s.name == parent), 0.0]
        at = j.vector("at", "length", default)
        rng = j.vector("range", "angle", [-math.pi, math.pi])
        if not rng[0] < rng[1]:
            raise j.error("range", f"expected [lower, upper] with lower < upper, got {rng}")
        if rng[0] < -2 * math.pi or rng[1] > 2 * math.pi:
            raise j.error("range", "expected angles within ±360 deg")
        j.finish()
        out.append(Joint(name=name, parent=parent, child=child, at=at, range=rng))
    if not out:
        raise ModelError("expected at least one joint", key=t.path)
    return out


def _topological(
    segments: list[Segment], joints: list[Joint], support: Support, key: str
) -> list[Segment]:
    """Segments ordered parents first; rejects unconnected segments and cycles."""
    parent_of = {j.child: j.parent for j in joints}
    joint_of = {j.child: j.name for j in joints}
    for s in segments:
        if s.name not in parent_of:
            raise ModelError(
                f"segment '{s.name}' is not connected to the base: no joint has it as child",
                key=f"segments.{s.name}",
            )
    depth: dict[str, int] = {}
    for s in segments:
        seen = [s.name]
        b = parent_of[s.name]
        while b != support.name:
            if b in seen:
                cycle = " → ".join([*seen[seen.index(b) :], b])
                raise ModelError(
                    f"the joints form a cycle ({cycle}); segment '{s.name}' never reaches "
                    f"the support '{support.name}'",
                    key=f"{key}.{joint_of[b]}.parent",
                )
            seen.append(b)
            b = parent_of[b]
        depth[s.name] = len(seen)
    order = {s.name: i for i, s in enumerate(segments)}
    return sorted(segments, key=lambda s: (depth[s.name], order[s.name]))


def _point(value: Any, key: str, bodies: list[str], *, need_at: bool = True) -> Point:
    t = Table(value, key)
    body = t.string("body")
    if body not in bodies:
        raise t.error("body", f"unknown body '{body}'{did_you_mean(body, bodies)}")
    at = t.vector("at", "length") if need_at else (0.0, 0.0)
    t.finish()
    return Point(body=body, at=at)


def _moment_arm(value: Any, key: str) -> MomentArm:
    if not isinstance(value, dict):
        return ConstantMomentArm(check_quantity(value, "length", key, nonnegative=True))
    t = Table(value, key)
    if t.has("constant"):
        c = ConstantMomentArm(t.quantity("constant", "length", nonnegative=True))
        t.finish()
        return c
    variable = t.string("variable", "included_angle", choices=ANGLE_VARIABLES)
    variable_unit = t.string("variable_unit", "rad")
    value_unit = t.string("unit", "m")
    degree = t.integer("degree", 3, minimum=0)
    coeffs = t.array("coefficients")
    if len(coeffs) != degree + 1:
        raise t.error(
            "coefficients",
            f"a degree-{degree} polynomial needs {degree + 1} coefficients "
            f"(highest power first), got {len(coeffs)}",
        )
    si: list[float] = []
    for i, c in enumerate(coeffs):
        power = degree - i
        ck = f"{t.key('coefficients')}[{i}]"
        if isinstance(c, str):
            si.append(check_quantity(c, "length", ck, per_angle_power=power))
        else:
            unit = f"{value_unit} / ({variable_unit})**{power}" if power else value_unit
            scale = check_quantity(f"1 {unit}", "length", t.key("unit"), per_angle_power=power)
            x = check_quantity(c, "length", ck) * scale
            if not math.isfinite(x):
                raise ModelError(f"expected a finite coefficient, got {c!r}", key=ck)
            si.append(x)
    t.finish()
    return PolynomialMomentArm(coefficients=tuple(si), variable=variable)  # type: ignore[arg-type]


def _path(t: Table, model: Model) -> PointsPath | EffectivePath:
    bodies = list(model.body_names)
    kind = t.string("type", choices=("points", "effective"))
    if kind == "points":
        pts = [_point(t.raw("origin"), t.key("origin"), bodies)]
        for i, v in enumerate(t.array("via", [])):
            pts.append(_point(v, f"{t.key('via')}[{i}]", bodies))
        pts.append(_point(t.raw("insertion"), t.key("insertion"), bodies))
        t.finish()
        for a, b, k in zip(pts[:-1], pts[1:], range(len(pts)), strict=False):
            if a.at == b.at and a.body == b.body:
                raise ModelError(
                    f"consecutive path points {k} and {k + 1} coincide; a path piece "
                    "needs two distinct points",
                    key=t.path,
                )
        path: PointsPath | EffectivePath = PointsPath(points=tuple(pts))
        if not model.crossed_joints(Muscle("?", 1.0, path, 0.0, 1.0)):
            raise ModelError(
                "the path crosses no joint (all its points are on one body)", key=t.path
            )
        return path
    origin = _point(t.raw("origin"), t.key("origin"), bodies)
    insertion = _point(t.raw("insertion"), t.key("insertion"), bodies, need_at=False)
    jt = t.table("joints")
    spanned = model.joints_between(origin.body, insertion.body)
    if not spanned:
        raise ModelError(
            f"origin and insertion are both on '{origin.body}'; the path crosses no joint",
            key=t.key("insertion"),
        )
    crossings = []
    for jname in list(jt.data):
        if jname not in spanned:
            raise jt.error(
                jname,
                f"the path from '{origin.body}' to '{insertion.body}' does not cross joint "
                f"'{jname}'; it crosses {', '.join(spanned)}",
            )
        c = jt.table(jname)
        action = c.string("action", choices=ACTIONS)
        arm = _moment_arm(c.raw("moment_arm"), c.key("moment_arm"))
        c.finish()
        crossings.append(JointCrossing(joint=jname, action=action, moment_arm=arm))  # type: ignore[arg-type]
    missing = [j for j in spanned if j not in jt.data]
    if missing:
        raise ModelError(
            f"the path from '{origin.body}' to '{insertion.body}' crosses "
            f"{', '.join(spanned)}; give a moment arm and action for {', '.join(missing)}",
            key=jt.path,
        )
    t.finish()
    crossings.sort(key=lambda c: spanned.index(c.joint))
    path = EffectivePath(origin=origin, insertion_body=insertion.body, crossings=tuple(crossings))
    _check_effective_geometry(model, path, t.path)
    return path


def _check_effective_geometry(model: Model, path: EffectivePath, key: str) -> None:
    """The wrapping construction of an effective path exists over the joints' ranges: each
    moment arm is non-negative, the effective origin lies outside the first joint's circle,
    and consecutive circles have a common tangent (their centres, fixed on the body
    between them, are farther apart than the difference of signed radii)."""
    walk = model.walk(path.origin_body, path.insertion_body)
    radii: list[tuple[float, float]] = []  # (r_min, r_max) over the joint's range
    for jname, _ in walk:
        c = path.crossing(jname)
        lo, hi = model.joint(jname).range
        rs = [c.moment_arm.magnitude(lo + (hi - lo) * i / 180) for i in range(181)]
        if min(rs) < 0:
            raise ModelError(
                f"the moment arm about {jname} is negative ({min(rs) * 1e3:.3g} mm) within the "
                f"joint's range {math.degrees(lo):g}..{math.degrees(hi):g} deg; narrow the "
                f"joint's range or correct the polynomial",
                key=f"{key}.joints.{jname}.moment_arm",
            )
        radii.append((min(rs), max(rs)))

    def centre(jname: str, body: str) -> tuple[float, float]:
        j = model.joint(jname)
        return j.at if j.parent == body else (0.0, 0.0)

    j0 = walk[0][0]
    c0 = centre(j0, path.origin_body)
    d = math.dist(path.origin.at, c0)
    if not d > radii[0][1]:
        raise ModelError(
            f"the effective origin is {d * 1e3:.3g} mm from joint {j0}, inside its largest "
            f"moment arm ({radii[0][1] * 1e3:.3g} mm over the joint's range): no line through it "
            f"keeps that moment arm; move the origin farther from the joint",
            key=f"{key}.origin",
        )
    for k in range(len(walk) - 1):
        (ja, out_a), (jb, out_b) = walk[k], walk[k + 1]
        body = model.joint(ja).child if out_a else model.joint(ja).parent
        dist = math.dist(centre(ja, body), centre(jb, body))
        sa = 1 if path.crossing(ja).action == "flexor" else -1
        sb = 1 if path.crossing(jb).action == "flexor" else -1
        ea, eb = (-sa if out_a else sa), (-sb if out_b else sb)
        worst = max(abs(eb * rb - ea * ra) for ra in radii[k] for rb in radii[k + 1])
        if not dist > worst:
            raise ModelError(
                f"joints {ja} and {jb} are {dist * 1e3:.3g} mm apart, too close for their "
                f"moment arms (up to {worst * 1e3:.3g} mm combined): the path has no common "
                "tangent",
                key=f"{key}.joints",
            )


def _muscles(t: Table, model: Model, smin: float, smax: float) -> list[Muscle]:
    out = []
    for name in list(t.data):
        m = t.table(name)
        if name in model.body_names:
            raise ModelError(f"duplicate name '{name}': a body is called so too", key=m.path)
        full_name = m.string("full_name", "")
        pcsa = m.quantity("pcsa", "area", positive=True)
        lo = m.quantity("stress_min", "stress", smin, nonnegative=True)
        hi = m.quantity("stress_max", "stress", smax, positive=True)
        if lo > hi:
            raise m.error("stress_min", f"σ_min = {lo:g} Pa exceeds σ_max = {hi:g} Pa")
        path = _path(m.table("path"), model)
        m.finish()
        out.append(Muscle(name, pcsa, path, lo, hi, full_name))
    return out


def default_markers(model: Model) -> tuple[Marker, ...]:
    """One marker per joint centre (named after the joint) and one per leaf segment's
    distal end (``<segment>_end``), in model order."""
    out = [Marker(j.name, j.child, (0.0, 0.0)) for j in model.joints]
    parents = {j.parent for j in model.joints}
    for s in model.segments:
        if s.name not in parents:
            out.append(Marker(f"{s.name}_end", s.name, (s.length, 0.0)))
    return tuple(out)


def _markers(t: Table, model: Model) -> tuple[Marker, ...]:
    if not t.data:
        return default_markers(model)
    bodies = list(model.body_names)
    out = []
    for name in list(t.data):
        p = _point(t.raw(name), t.key(name), bodies)
        out.append(Marker(name, p.body, p.at))
    t.finish()
    return tuple(out)


def _point_masses(root: Table, name: str, segs: list[str]) -> list[PointMass]:
    out = []
    for i, v in enumerate(root.array(name, [])):
        t = Table(v, f"{name}[{i}]")
        body = t.string("body")
        if body not in segs:
            raise t.error("body", f"unknown segment '{body}'{did_you_mean(body, segs)}")
        out.append(
            PointMass(body, t.quantity("mass", "mass", positive=True), t.vector("at", "length"))
        )
        t.finish()
    return out


def _loads(root: Table, name: str, segs: list[str]) -> list[Load]:
    out = []
    for i, v in enumerate(root.array(name, [])):
        t = Table(v, f"{name}[{i}]")
        body = t.string("body")
        if body not in segs:
            raise t.error("body", f"unknown segment '{body}'{did_you_mean(body, segs)}")
        out.append(Load(body, t.vector("at", "length"), t.vector("force", "force")))
        t.finish()
    return out


# ---------------------------------------------------------------------------------------
# model → document
# ---------------------------------------------------------------------------------------
def _vec(v: tuple[float, float]) -> list[float]:
    return [float(v[0]), float(v[1])]


def _point_doc(p: Point, with_at: bool = True) -> dict[str, Any]:
    return {"body": p.body, "at": _vec(p.at)} if with_at else {"body": p.body}


def _arm_doc(arm: MomentArm) -> Any:
    if isinstance(arm, ConstantMomentArm):
        return {"constant": arm.value}
    return {
        "variable": arm.variable,
        "degree": arm.degree,
        "coefficients": list(arm.coefficients),
    }


def path_to_document(path: PointsPath | EffectivePath) -> dict[str, Any]:
    """A muscle path as a document table (plain SI numbers)."""
    if isinstance(path, PointsPath):
        d: dict[str, Any] = {"type": "points", "origin": _point_doc(path.points[0])}
        if len(path.points) > 2:
            d["via"] = [_point_doc(p) for p in path.points[1:-1]]
        d["insertion"] = _point_doc(path.points[-1])
        return d
    return {
        "type": "effective",
        "origin": _point_doc(path.origin),
        "insertion": {"body": path.insertion_body},
        "joints": {
            c.joint: {"action": c.action, "moment_arm": _arm_doc(c.moment_arm)}
            for c in path.crossings
        },
    }


def model_to_document(model: Model) -> dict[str, Any]:
    """The model as a document in plain SI numbers (see :meth:`Model.to_document`)."""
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
        },
        "segments": {
            s.name: {"mass": s.mass, "length": s.length, "com": _vec(s.com), "inertia": s.inertia}
            for s in model.segments
        },
        "joints": {
            j.name: {
                "parent": j.parent,
                "child": j.child,
                "at": _vec(j.at),
                "range": _vec(j.range),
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
        md["path"] = path_to_document(m.path)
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
    return doc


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
    blob = json.dumps(canon(doc), sort_keys=True, ensure_ascii=True)
    return hashlib.sha256(blob.encode()).hexdigest()
