"""Reading a parsed TOML document into a validated :class:`~symbio.model.types.Model`.

The file format (see the bundled symbio/models/upper_limb.toml for a commented example)::

    [model]      name, title, gravity, stress_min, stress_max, reference_posture, assumptions
    [tasks.NAME]               angles = { JOINT = [start, peak] }, description, duration,
                               frames, rate (synthetic tasks; the first is the default)
    [support]    name, motion = "fixed" | "prescribed", position = [x, y]
    [segments.NAME]            mass, length, com = [ξ, η], inertia
    [joints.NAME]              parent, child, at = [ξ, η] (on the parent)
    [muscles.NAME]             pcsa, full_name, stress_min, stress_max
    [muscles.NAME.physiology]  optional Hill-type unit (symbio.model.hill): optimal_fiber_length,
                               tendon_slack_length, max_isometric_force, pennation_angle,
                               max_contraction_velocity, activation_time,
                               deactivation_time, min_activation, curves
    [muscles.NAME.path]        type = one of the path types (symbio.model.paths), e.g.
                               "points":    origin, via = [...], insertion  ({body, at})
                               "effective": origin = {body, at}, insertion = {body},
                                            joints.J = {action, moment_arm}
    [[point_masses]]           body, mass, at
    [[loads]]                  body, at, force = [Fx, Fy]
    [external_loads.NAME]      body, description (time-varying loads given with the motion)
    [markers]                  NAME = {body, at}  (default: one per joint centre, named
                               after the joint, and one per leaf segment end, "<seg>_end")

A variant file instead holds ``base = "other.toml"``, an optional ``[model]`` table
(name, title, assumptions) and ``[[changes]]`` (see :mod:`symbio.model.operations`).

Quantities are numbers in SI or strings with units ("150 mm^2", "0.75 MPa"). Writing a
model back is :mod:`symbio.model.serialize`.
"""

from __future__ import annotations

import math
from typing import Any

from symbio.model.errors import ModelError, did_you_mean
from symbio.model.functions import parse_function
from symbio.model.hill import parse_hill_unit
from symbio.model.names import check_name
from symbio.model.paths import PATH_TYPES, PathBase
from symbio.model.reader import Table, parse_point
from symbio.model.types import (
    Coordinate,
    ExternalLoad,
    Joint,
    JointLocation,
    Load,
    Marker,
    Model,
    Muscle,
    PointMass,
    Segment,
    Support,
    Task,
)

__all__ = ["build_model", "default_markers"]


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
    name = check_name(meta.string("name", "model"), meta.key("name"), "model")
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
    external = _external_loads(root.table("external_loads", {}), shell)
    markers = _markers(root.table("markers", {}), shell)

    posture: dict[str, float] = {}
    joint_names = [j.name for j in joints]
    for jname in list(posture_table.data):
        if jname not in joint_names:
            raise posture_table.error(
                jname, f"unknown joint '{jname}'{did_you_mean(jname, joint_names)}"
            )
        posture[jname] = posture_table.quantity(jname, "angle")
        lo, hi = next(j.range for j in joints if j.name == jname)
        if not lo <= posture[jname] <= hi:  # the moment arms there would be extrapolated
            raise posture_table.error(
                jname,
                f"{math.degrees(posture[jname]):g} deg is outside the joint's range "
                f"{math.degrees(lo):g}..{math.degrees(hi):g} deg",
            )
    posture_table.finish()
    for j in joints:  # 0, or the nearest end of the range
        posture.setdefault(j.name, min(max(0.0, j.range[0]), j.range[1]))
    if meta.has("synthetic_task"):
        raise meta.error(
            "synthetic_task",
            "the synthetic task is a table of its own now: [tasks.NAME] with angles = "
            "{ JOINT = [start, peak] } (and optional description, duration, frames, rate)",
        )
    tasks = _tasks(root.table("tasks", {}), joints)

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
        tasks=tasks,
        stress_min=stress_min,
        stress_max=stress_max,
        markers=markers,
        external_loads=external,
        source=source,
        assumptions=assumptions,
    )


def _external_loads(t: Table, model: Model) -> tuple[ExternalLoad, ...]:
    """``[external_loads.NAME]``: ``body`` (a segment), an optional ``description`` and
    ``applied_to`` (the body name an ExternalLoads file applies it to, when that body is
    lumped into this segment: a welded foot bone)."""
    segs = [s.name for s in model.segments]
    out = []
    for name in list(t.data):
        check_name(name, t.key(name), "external load")
        e = t.table(name)
        body = e.string("body")
        if body not in segs:
            hint = (" (the support takes no loads: they would do no work)"
                    if body == model.support.name else did_you_mean(body, segs))
            raise e.error("body", f"unknown segment '{body}'{hint}")
        applied_to = e.string("applied_to", "")
        if applied_to:
            check_name(applied_to, e.key("applied_to"), "body")
        out.append(ExternalLoad(name, body, e.string("description", ""), applied_to))
        e.finish()
    t.finish()
    return tuple(out)


def _tasks(t: Table, joints: list[Joint]) -> tuple[Task, ...]:
    """``[tasks.NAME]``: the synthetic tasks, in file order (the first is the default)."""
    out = []
    for name in list(t.data):
        check_name(name, t.key(name), "task")
        out.append(_task(t.table(name), name, joints))
    t.finish()
    return tuple(out)


def _task(t: Table, name: str, joints: list[Joint]) -> Task:
    """``angles = { JOINT = [start, peak] }``: the joint angle θ at the task's start (and
    end) and at its middle, inside the joint's range; description, duration, frames, rate."""
    by_name = {j.name: j for j in joints}
    table = t.table("angles")
    angles: dict[str, tuple[float, float]] = {}
    for jname in list(table.data):
        if jname not in by_name:
            raise table.error(jname, f"unknown joint '{jname}'{did_you_mean(jname, list(by_name))}")
        start, peak = table.vector(jname, "angle")
        lo, hi = by_name[jname].range
        if not (lo <= min(start, peak) and max(start, peak) <= hi):
            raise table.error(
                jname,
                f"the task's angles {math.degrees(start):g}, {math.degrees(peak):g} deg leave "
                f"the joint's range {math.degrees(lo):g}..{math.degrees(hi):g} deg",
            )
        angles[jname] = (start, peak)
    table.finish()
    task = Task(
        name=name,
        angles=angles,
        description=t.string("description", ""),
        duration=t.quantity("duration", "time", 1.79, positive=True),
        frames=t.integer("frames", 90, minimum=4),
        rate=t.quantity("rate", "frequency", 50.0, positive=True),
    )
    if task.frames > 100_000:
        raise t.error("frames", f"at most 100000 frames, got {task.frames}")
    t.finish()
    return task


def _strings(t: Table, name: str) -> list[str]:
    items = t.array(name, [])
    for i, s in enumerate(items):
        if not isinstance(s, str):
            raise ModelError("expected a string", key=f"{t.key(name)}[{i}]")
    return items


def _support(t: Table) -> Support:
    name = check_name(t.string("name", "S0"), t.key("name"), "support")
    motion = t.string("motion", "fixed", choices=("fixed", "prescribed"))
    position = t.vector("position", "length", [0.0, 0.0])
    coordinates = None
    if t.has("coordinates"):
        cols = _strings(t, "coordinates")
        if len(cols) != 2 or cols[0] == cols[1]:
            raise t.error("coordinates", "expected two distinct names: the motion columns of "
                          "the support's x and y (a floating base's tx, ty)")
        for i, c in enumerate(cols):
            check_name(c, f"{t.key('coordinates')}[{i}]", "coordinate")
        coordinates = (cols[0], cols[1])
    t.finish()
    return Support(name=name, motion=motion, position=position,  # type: ignore[arg-type]
                   coordinates=coordinates)


def _segments(t: Table, support: Support) -> list[Segment]:
    if not t.data:
        raise ModelError("expected at least one segment", key=t.path)
    out = []
    for name in list(t.data):
        check_name(name, t.key(name), "segment")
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


def _location(j: Table) -> JointLocation:
    """``location = { xi = F, eta = F }``: a centre that moves on the parent with the
    joint's angle, each coordinate a number [m] or ``{theta = [...], value = [...]}`` (an
    OpenSim SimmSpline of the angle in rad, values in m)."""
    t = j.table("location")
    xi = parse_function(t.raw("xi"), t.key("xi"))
    eta = parse_function(t.raw("eta"), t.key("eta"))
    t.finish()
    if j.has("at"):
        raise j.error("at", "a joint with a moving 'location' takes no 'at'")
    return JointLocation(xi=xi, eta=eta)


def _joints(t: Table, support: Support, segments: list[Segment]) -> list[Joint]:
    seg_names = [s.name for s in segments]
    bodies = [support.name, *seg_names]
    out: list[Joint] = []
    children: dict[str, str] = {}
    for name in list(t.data):
        check_name(name, t.key(name), "joint")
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
            lo_deg, hi_deg = (math.degrees(v) for v in rng)
            raise j.error(
                "range",
                f"expected [lower, upper] with lower < upper, got [{lo_deg:g}, {hi_deg:g}] deg",
            )
        if rng[0] < -2 * math.pi or rng[1] > 2 * math.pi:
            raise j.error("range", "expected angles within ±360 deg")
        coords = _coordinates(j)
        location = _location(j) if j.has("location") else None
        if location is not None:
            at = tuple(float(v) for v in location.at(0.0))
        j.finish()
        out.append(Joint(name=name, parent=parent, child=child, at=at, range=rng,
                         coordinates=coords, location=location))
    if not out:
        raise ModelError("expected at least one joint", key=t.path)
    _distinct_coordinates(t, out, seg_names, support)
    return out


def _coordinates(j: Table) -> tuple[Coordinate, ...]:
    """``coordinates = ["elbow_flexion", { name = "ankle_angle_r", sign = 1, offset =
    "90 deg" }]``: the names the joint's angle goes by in motion files."""
    items = j.array("coordinates", [])
    out = []
    for i, item in enumerate(items):
        key = f"{j.key('coordinates')}[{i}]"
        if isinstance(item, str):
            item = {"name": item}
        c = Table(item, key)
        name = check_name(c.string("name"), c.key("name"), "coordinate")
        sign = c.raw("sign", 1)
        if isinstance(sign, bool) or sign not in (1, -1):
            raise c.error("sign", f"expected 1 or -1, got {sign!r}")
        offset = c.quantity("offset", "angle", 0.0)
        if not abs(offset) <= 2 * math.pi:
            raise c.error("offset", f"expected an angle within ±360 deg, got "
                                    f"{math.degrees(offset):g} deg (a bare number is radians)")
        c.finish()
        out.append(Coordinate(name=name, sign=float(sign), offset=offset))
    return tuple(out)


def _distinct_coordinates(t: Table, joints: list[Joint], segments: list[str],
                          support: Support) -> None:
    """A coordinate name belongs to one joint (or to the support's x or y) and names no
    joint or segment."""
    owner: dict[str, str] = {}
    joint_names = {x.name for x in joints}
    for i, c in enumerate(support.coordinates or ()):
        if c in segments or c in joint_names:
            raise ModelError(
                f"support coordinate '{c}' is the name of a joint or segment of the model; a "
                "column would be ambiguous",
                key=f"support.coordinates[{i}]",
            )
        owner[c] = f"the support ({'xy'[i]})"
    for j in joints:
        for i, c in enumerate(j.coordinates):
            key = f"{t.key(j.name)}.coordinates[{i}]"
            if c.name in owner:
                first = owner[c.name]
                both = (f"{first} and joint '{j.name}'" if first.startswith("the support")
                        else f"joints '{first}' and '{j.name}'")
                raise ModelError(
                    f"coordinate name '{c.name}' is given to {both}; a column would be "
                    "ambiguous",
                    key=key,
                )
            if c.name in segments or (c.name != j.name and c.name in {x.name for x in joints}):
                raise ModelError(
                    f"coordinate name '{c.name}' is the name of a joint or segment of the "
                    "model; a column would be ambiguous",
                    key=key,
                )
            owner[c.name] = j.name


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


def _path(t: Table, model: Model) -> PathBase:
    kind = t.string("type", choices=tuple(PATH_TYPES))
    return PATH_TYPES[kind].parse(t, model)


def _muscles(t: Table, model: Model, smin: float, smax: float) -> list[Muscle]:
    out = []
    for name in list(t.data):
        check_name(name, t.key(name), "muscle")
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
        unit = (parse_hill_unit(m.table("physiology"), pcsa * hi)
                if m.has("physiology") else None)
        m.finish()
        out.append(Muscle(name, pcsa, path, lo, hi, full_name, unit))
    return out


def default_markers(model: Model) -> tuple[Marker, ...]:
    """One marker per joint centre (named after the joint) and one per leaf segment's
    distal end (``<segment>_end``), in model order. A joint whose centre moves with its
    angle has no fixed place on its parent: its marker (at the child's origin) fixes the
    child only, and a second one, ``<joint>_<parent>``, sits on the parent segment at the
    centre's θ = 0 place."""
    out = [Marker(j.name, j.child, (0.0, 0.0)) for j in model.joints]
    out += [Marker(f"{j.name}_{j.parent}", j.parent, tuple(j.at)) for j in model.joints
            if j.location is not None and j.parent != model.support.name]
    parents = {j.parent for j in model.joints}
    for s in model.segments:
        if s.name not in parents:
            out.append(Marker(f"{s.name}_end", s.name, (s.length, 0.0)))
    return tuple(out)


def _markers(t: Table, model: Model) -> tuple[Marker, ...]:
    if not t.data:
        markers = default_markers(model)
        names = [j.name for j in model.joints]
        for mk in markers[len(names) :]:
            if mk.name in names:
                what = (f"the end of segment '{mk.body}'" if mk.name.endswith("_end")
                        else f"a point of '{mk.body}' at a moving joint centre")
                raise ModelError(
                    f"joint '{mk.name}' and {what} would both name the default marker "
                    f"'{mk.name}'; rename one, or declare [markers]",
                    key=f"joints.{mk.name}",
                )
        return markers
    bodies = list(model.body_names)
    out = []
    for name in list(t.data):
        check_name(name, t.key(name), "marker")
        p = parse_point(t.raw(name), t.key(name), bodies)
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


