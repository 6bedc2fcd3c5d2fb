"""Read the planar subset of an OpenSim model (.osim) into a symbio model file (TOML).

Run in a subprocess (it imports ``opensim``; ``symbio import-osim`` does so)::

    python -m symbio.opensim.importer MODEL.osim OUT.toml [--fit-moment-arms]
        [--sigma-max MPA] [--support-name NAME]

Mapping (the inverse of :mod:`symbio.opensim.export`):

- ground is the (fixed) support; every Body a segment. A body-frame point (x, y, 0) is the
  segment-local point (ξ, η) = (−y, x), relative to the body's proximal joint (the child
  frame of its PinJoint). Mass, mass centre and Izz (about the mass centre) are taken over.
- every Joint must be a PinJoint about z with parent/child frames not rotated and without
  z offsets; its coordinate is the joint's relative angle, its range the joint range and its
  default value the reference posture. A segment's length is the distance to its (farthest)
  child joint; a leaf's is the farthest path point or marker along its −y axis.
- PathActuators and Muscles with plain PathPoints become ``points`` paths with
  pcsa = F_max / σ_max (σ_max = 0.75 MPa unless ``--sigma-max``); σ_min = min control · σ_max
  when all actuators agree on a finite non-negative min control, else 0. A Muscle also
  gets a ``physiology`` table (a rigid-tendon Hill unit: F₀, optimal fibre length, tendon
  slack length, pennation, v_max, activation time constants, a_min = its min control; a
  DeGrooteFregly2016Muscle its passive-force switch, a Thelen2003Muscle Thelen curves);
  what that changes is noted (another curve family read with De Groote's curves, a
  compliant tendon read as rigid).
- with ``--fit-moment-arms``, OpenSim's moment arm of each muscle about each crossed joint
  is sampled over the joint's range (the other coordinates at their defaults), fitted by a
  cubic in the included angle α [deg] (r in mm, like seed 004 Table 1), and the muscle
  written as an ``effective`` path (with l0 = OpenSim's length at θ = 0 for a muscle with
  physiology) — unless the fit changes sign within the range or the
  effective geometry is impossible, in which case it keeps its ``points`` path.

Anything else that matters (other joint types, rotated or out-of-plane frames, conditional,
moving or wrapping paths, out-of-plane gravity) is rejected with an error naming the OpenSim
component (exit status 2).
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

SIGMA_MAX_DEFAULT = 0.75e6  # Pa, seed 004 §2
N_SAMPLES = 61
PLANE_TOL = 1e-12


class OsimImportError(Exception):
    """The OpenSim model is outside the planar subset symbio can import."""


def _name(name: str, what: str) -> str:
    """An OpenSim name that is also a symbio name (:data:`symbio.model.names.NAME_RULE`),
    else an :class:`OsimImportError` naming the component."""
    from symbio.model.names import NAME_RULE, is_name

    if not is_name(name):
        shown = repr(name) if len(name) <= 40 else repr(name[:30]) + "…"
        raise OsimImportError(f"{what}: the name {shown} is not a symbio name: {NAME_RULE}")
    return name


def _one_line(text: object) -> str:
    """``text`` on one line without control characters (a TOML comment)."""
    return "".join(c if c.isprintable() else " " for c in str(text))


def _vec(v) -> tuple[float, float, float]:
    return (float(v.get(0)), float(v.get(1)), float(v.get(2)))


def _frame_in_body(osim, frame, what: str) -> tuple[str, np.ndarray]:
    """(base body name, translation of ``frame``'s origin in it); the frame must not be
    rotated with respect to its base."""
    base = frame.findBaseFrame()
    tf = frame.findTransformInBaseFrame()
    rot = _vec(tf.R().convertRotationToBodyFixedXYZ())
    if any(abs(a) > PLANE_TOL for a in rot):
        raise OsimImportError(
            f"{what}: frame '{frame.getName()}' is rotated by {rot} rad (body-fixed XYZ) with "
            f"respect to '{base.getName()}'; only unrotated frames (rotation about z only, via "
            "the coordinate) are planar"
        )
    return base.getName(), np.array(_vec(tf.p()))


def _check_plane(p: np.ndarray, what: str) -> None:
    if abs(p[2]) > PLANE_TOL:
        raise OsimImportError(f"{what}: z = {p[2]:g} m is out of the x-y plane")


def read_osim(
    osim_file: str | Path,
    sigma_max: float = SIGMA_MAX_DEFAULT,
    support_name: str = "ground",
    fit: bool = False,
    loads_file: str | Path | None = None,
) -> tuple[dict, list[str]]:
    """The symbio document of a planar OpenSim model and the report lines (fit errors,
    notes). Raises :class:`OsimImportError` for anything outside the planar subset."""
    import opensim as osim

    from symbio.opensim.export import no_log_file

    no_log_file()
    om = osim.Model(str(osim_file))
    state = om.initSystem()
    ground = om.getGround().getName()
    notes: list[str] = []
    _name(om.getName(), "Model")
    _name(support_name, "--support-name")

    g = _vec(om.getGravity())
    if abs(g[0]) > PLANE_TOL or abs(g[2]) > PLANE_TOL or g[1] > 0:
        raise OsimImportError(f"model gravity {g}: expected (0, -g, 0)")

    # --- joints: hinges about z (PinJoints, CustomJoints), welds, a planar floating base
    joints: dict[str, dict[str, Any]] = {}
    offset: dict[str, np.ndarray] = {ground: np.zeros(3)}  # body origin → proximal joint
    welds: dict[str, tuple[str, np.ndarray]] = {}  # welded body → (parent, its origin there)
    support: dict[str, Any] = {"name": support_name, "motion": "fixed", "position": [0.0, 0.0]}
    jset = om.getJointSet()
    raw_joints = []
    for i in range(jset.getSize()):
        j = jset.get(i)
        kind = j.getConcreteClassName()
        what = f"{kind} '{j.getName()}'"
        _name(j.getName(), what)
        pbody, pt = _frame_in_body(osim, j.getParentFrame(), what)
        cbody, ct = _frame_in_body(osim, j.getChildFrame(), what)
        if cbody in offset or cbody in welds:
            raise OsimImportError(f"{what}: body '{cbody}' has more than one parent joint")
        if cbody == ground:
            raise OsimImportError(f"{what}: ground cannot be a joint's child")
        if kind == "WeldJoint":  # lumped into its parent below
            welds[cbody] = (pbody, pt - ct)
            continue
        if kind == "PinJoint":
            spec = {"rotation": j.get_coordinates(0), "x": None, "y": None}
        elif kind == "CustomJoint":
            spec = _custom_joint(osim, osim.CustomJoint.safeDownCast(j), what)
        else:
            raise OsimImportError(f"{what}: only PinJoints, CustomJoints (a rotation about z, "
                                  "translations in x-y) and WeldJoints are planar")
        if (spec["x"] or spec["y"]) and np.any(np.abs(ct[:2]) > PLANE_TOL):
            raise OsimImportError(f"{what}: a translating joint's child frame must sit at "
                                  f"its body's origin in x-y (it is at {ct[:2]})")
        offset[cbody] = ct
        raw_joints.append((j, pbody, pt, cbody, spec))
    bset = om.getBodySet()
    for i in range(bset.getSize()):
        _name(bset.get(i).getName(), f"Body '{bset.get(i).getName()}'")
        if bset.get(i).getName() not in offset and bset.get(i).getName() not in welds:
            raise OsimImportError(f"Body '{bset.get(i).getName()}' has no parent joint")

    def root(body: str, p: np.ndarray) -> tuple[str, np.ndarray]:
        """(the segment a body is lumped into, ``p`` in that segment's body frame)."""
        while body in welds:
            body, o = welds[body][0], welds[body][1]
            p = p + o
        return body, p

    def local(body: str, p: np.ndarray, what: str) -> list[float]:
        body, p = root(body, np.asarray(p, float))
        if body == ground:
            return [float(p[0]), float(p[1])]
        q = p - offset[body]
        return [float(-q[1]), float(q[0])]

    def name(body: str) -> str:
        body = root(body, np.zeros(3))[0]
        return support_name if body == ground else body

    def local_functions(body: str, fx, fy) -> tuple[Any, Any]:
        """(ξ(θ), η(θ)) of a point whose body-frame x, y are functions (``fx``, ``fy``)."""
        from symbio.model.functions import Constant

        c = local(body, np.zeros(3), "")  # the body frame's origin, local
        xi = _affine(fy if fy is not None else Constant(0.0), -1.0, c[0])
        eta = _affine(fx if fx is not None else Constant(0.0), 1.0, c[1])
        return xi, eta

    coords = {}
    posture: dict[str, float] = {}
    coord_joint: dict[str, str] = {}
    for j, pbody, pt, cbody, spec in raw_joints:
        c = spec["rotation"]
        coords[j.getName()] = c
        coord_joint[c.getName()] = j.getName()
        posture[j.getName()] = float(c.getDefaultValue())
        jd: dict[str, Any] = {"parent": name(pbody), "child": cbody}
        if spec.get("floating"):
            if pbody != ground:
                raise OsimImportError(f"{_kind(j)} '{j.getName()}': a joint that translates "
                                      "with its own coordinates must hang from ground")
            tx, ty = spec["floating"]
            support.update(motion="prescribed", coordinates=[tx.getName(), ty.getName()],
                           position=[float(tx.getDefaultValue()), float(ty.getDefaultValue())])
            jd["at"] = local(pbody, pt, "")
            notes.append(f"floating base: {cbody} on {_kind(j)} '{j.getName()}' — its "
                         f"translations {tx.getName()}, {ty.getName()} are the support's motion "
                         "(read from the motion file; inverse dynamics reports their forces)")
        elif spec["x"] is not None or spec["y"] is not None:
            from symbio.model.functions import Constant

            fx = _affine(spec["x"] or Constant(0.0), 1.0, float(pt[0]))
            fy = _affine(spec["y"] or Constant(0.0), 1.0, float(pt[1]))
            xi, eta = local_functions(pbody, fx, fy)
            jd["location"] = {"xi": xi.to_document(), "eta": eta.to_document()}
        else:
            jd["at"] = local(pbody, pt, f"{_kind(j)} '{j.getName()}'")
        jd["range"] = [float(c.getRangeMin()), float(c.getRangeMax())]
        joints[j.getName()] = jd
        if c.getName() != j.getName():  # motion files name the coordinate: keep its name
            from symbio.model.names import is_name

            if is_name(c.getName()):
                joints[j.getName()]["coordinates"] = [c.getName()]
            else:
                notes.append(
                    f"coordinate {_one_line(c.getName())!r} of {_kind(j)} '{j.getName()}' is "
                    "not a name symbio reads (its motion columns need --map)"
                )
    if welds:
        notes.append("welded bodies lumped into their parents: " + ", ".join(
            f"{b} into {name(b)}" for b in welds))
    out_of_plane = sorted({name(cb) for _, _, pt, cb, _ in raw_joints if abs(pt[2]) > PLANE_TOL})
    if out_of_plane:
        notes.append("out-of-plane (z) joint offsets do not change planar dynamics; path "
                     "points keep their z (a piece's length is 3-D, as OpenSim's): "
                     + ", ".join(out_of_plane))

    # --- markers -----------------------------------------------------------------------
    markers: dict[str, dict[str, Any]] = {}
    mset = om.getMarkerSet()
    renamed = []
    for i in range(mset.getSize()):
        mk = mset.get(i)
        what = f"Marker '{_one_line(mk.getName())}'"
        mname = _marker_name(mk.getName())
        if mname != mk.getName():
            renamed.append(f"{_one_line(mk.getName())} -> {mname}")
        _name(mname, what)
        if mname in markers:
            raise OsimImportError(f"{what}: its name becomes '{mname}', another marker's")
        body, t = _frame_in_body(osim, mk.getParentFrame(), what)
        p = t + np.array(_vec(mk.get_location()))
        markers[mname] = {"body": name(body), "at": local(body, p, what)}
    if renamed:
        notes.append("markers renamed to symbio names (their trajectory columns keep the "
                     "OpenSim names): " + ", ".join(renamed))

    # --- muscles -----------------------------------------------------------------------
    muscles: dict[str, dict[str, Any]] = {}
    paths = {}
    min_controls = []
    fset = om.getForceSet()
    for i in range(fset.getSize()):
        f = fset.get(i)
        kind = f.getConcreteClassName()
        what = f"{kind} '{f.getName()}'"
        act = osim.PathActuator.safeDownCast(f)
        if act is None:
            notes.append(f"skipped {what}: not a path actuator")
            continue
        _name(f.getName(), what)
        mus = osim.Muscle.safeDownCast(f)
        fmax = mus.getMaxIsometricForce() if mus is not None else act.getOptimalForce()
        gp = act.getGeometryPath()
        if gp.getWrapSet().getSize():
            raise OsimImportError(f"{what}: wrapping surfaces are not supported (the muscle "
                                  "would lose its wrap); remove them or the muscle")
        pps = gp.getPathPointSet()
        pts = []
        for k in range(pps.getSize()):
            pp = pps.get(k)
            pkind = pp.getConcreteClassName()
            pwhat = f"{what} point {pkind} '{pp.getName()}'"
            body, t = _frame_in_body(osim, pp.getParentFrame(), pwhat)
            frame = pp.getParentFrame()
            point: dict[str, Any] = {"body": name(body)}
            if pkind in ("PathPoint", "ConditionalPathPoint"):
                loc3 = np.array(_vec(osim.PathPoint.safeDownCast(pp).get_location())) \
                    if pkind == "PathPoint" else np.array(_vec(
                        osim.ConditionalPathPoint.safeDownCast(pp).get_location()))
                point["at"] = local(body, t + loc3, pwhat)
                z = float(frame.findStationLocationInGround(state, osim.Vec3(*loc3)).get(2))
            elif pkind == "MovingPathPoint":
                mp = osim.MovingPathPoint.safeDownCast(pp)
                fns, joint_of = [], set()
                for axis in ("x", "y", "z"):
                    fn = getattr(mp, f"get_{axis}_location")()
                    fn = _function(osim, fn, f"{pwhat} {axis}_location")
                    fns.append(fn)
                    cget = getattr(mp, f"get{axis.upper()}Coordinate")
                    if not fn.is_constant:
                        cn = cget().getName()
                        if cn not in coord_joint:
                            raise OsimImportError(f"{pwhat}: moves with coordinate '{cn}', "
                                                  "which is no hinge's angle")
                        joint_of.add(coord_joint[cn])
                if not fns[2].is_constant:
                    raise OsimImportError(f"{pwhat}: its z moves (out of the plane)")
                if len(joint_of) > 1:
                    raise OsimImportError(f"{pwhat}: moves with two joints' angles "
                                          f"({sorted(joint_of)})")
                zc = float(fns[2].value(0.0))
                fx, fy = _affine(fns[0], 1.0, float(t[0])), _affine(fns[1], 1.0, float(t[1]))
                xi, eta = local_functions(body, fx, fy)
                if joint_of:
                    point["moving"] = {"joint": joint_of.pop(), "xi": xi.to_document(),
                                       "eta": eta.to_document()}
                else:
                    point["at"] = [float(xi.value(0.0)), float(eta.value(0.0))]
                z = float(frame.findStationLocationInGround(
                    state, osim.Vec3(0.0, 0.0, zc)).get(2))
            else:
                raise OsimImportError(f"{pwhat}: only PathPoints, ConditionalPathPoints and "
                                      "MovingPathPoints are read")
            if abs(z) > PLANE_TOL:
                point["z"] = z
            if pkind == "ConditionalPathPoint":
                cp = osim.ConditionalPathPoint.safeDownCast(pp)
                cn = cp.getCoordinate().getName()
                if cn not in coord_joint:
                    raise OsimImportError(f"{pwhat}: its condition is on coordinate '{cn}', "
                                          "which is no hinge's angle")
                point["active"] = {"joint": coord_joint[cn],
                                   "range": [float(cp.get_range(0)), float(cp.get_range(1))]}
            pts.append(point)
        if len(pts) < 2:
            raise OsimImportError(f"{what}: needs at least two path points")
        path: dict[str, Any] = {"type": "points", "origin": pts[0]}
        if len(pts) > 2:
            path["via"] = pts[1:-1]
        path["insertion"] = pts[-1]
        muscles[f.getName()] = {"pcsa": float(fmax) / sigma_max, "path": path}
        if mus is not None:
            muscles[f.getName()]["physiology"] = _hill_unit(osim, mus, what, notes)
        paths[f.getName()] = gp
        min_controls.append(float(act.getMinControl()))

    smin = 0.0
    if min_controls and all(c == min_controls[0] for c in min_controls):
        if math.isfinite(min_controls[0]) and min_controls[0] >= 0:
            smin = min_controls[0] * sigma_max

    # --- segments (welded bodies lumped into the segment they hang from) ----------------
    segments: dict[str, dict[str, Any]] = {}
    lumped: dict[str, list[tuple[float, np.ndarray, float]]] = {}  # seg → (m, com, Izz)
    for i in range(bset.getSize()):
        b = bset.get(i)
        seg, com3 = root(b.getName(), np.array(_vec(b.getMassCenter())))
        if seg == ground:
            notes.append(f"Body '{b.getName()}' is welded to ground: its mass is left out")
            continue
        lumped.setdefault(seg, []).append(
            (float(b.getMass()), com3, float(b.getInertia().getMoments().get(2))))
    for i in range(bset.getSize()):
        bn = bset.get(i).getName()
        if bn in welds:
            continue
        what = f"Body '{bn}'"
        parts = lumped[bn]
        mass = sum(m for m, _, _ in parts)
        com3 = sum(m * c for m, c, _ in parts) / mass if mass > 0 else parts[0][1]
        izz = sum(I + m * float(np.sum((c[:2] - com3[:2]) ** 2)) for m, c, I in parts)
        com = local(bn, com3, f"{what} mass_center")
        children = [np.hypot(*(jd["at"] if "at" in jd else _location_at0(jd)))
                    for jd in joints.values() if jd["parent"] == bn]
        if children:
            length = max(children)
        else:
            xs = [
                p["at"][0] for m in muscles.values() for p in _points(m["path"])
                if p["body"] == bn and "at" in p
            ]
            xs += [mk["at"][0] for mk in markers.values() if mk["body"] == bn]
            length = max(xs, default=0.0)
            if not length > 0:
                length = 2 * com[0] if com[0] > 0 else 0.1
                notes.append(f"segment {bn}: no distal point; length taken as "
                             f"{length:g} m")
        segments[bn] = {
            "mass": float(mass),
            "length": float(length),
            "com": com,
            "inertia": float(izz),
        }
    if loads_file is not None:
        external = _external_loads(loads_file, name)
        for fname, entry in external.items():
            if entry["body"] not in segments:
                raise OsimImportError(
                    f"{loads_file}: ExternalForce '{fname}' is applied to "
                    f"'{_one_line(entry.get('applied_to', entry['body']))}', which is not a "
                    "body of the model (or is welded to ground)")
    else:
        external = {}

    doc: dict[str, Any] = {
        "model": {
            "name": om.getName(),
            "title": f"Imported from OpenSim model {Path(osim_file).name}",
            "gravity": -g[1],
            "stress_min": smin,
            "stress_max": sigma_max,
            "reference_posture": posture,
        },
        "support": support,
        "segments": segments,
        "joints": joints,
        "muscles": muscles,
    }
    if markers:
        doc["markers"] = markers
    if external:
        doc["external_loads"] = external
    if fit:
        notes += _fit(osim, om, state, doc, coords, paths, posture)
    notes += _drop_units_without_fibre(doc)
    return doc, _grouped(notes)


def _drop_units_without_fibre(doc: dict) -> list[str]:
    """Hill units whose rigid-tendon reading leaves the fibre no length somewhere in the
    crossed joints' ranges (OpenSim's tendon is compliant there) are left out, the muscle
    an ideal force generator, with a note giving the posture and the unit's values (a
    model with them would be refused by symbio check: the tendon is longer than the
    musculotendon path)."""
    from symbio.geometry.fibres import fibre_ranges
    from symbio.model.parse import build_model

    if not any("physiology" in m for m in doc["muscles"].values()):
        return []
    model = build_model(copy.deepcopy({k: v for k, v in doc.items() if k != "_fit"}))
    lines = []
    for name, r in fibre_ranges(model).items():
        if r.slack > 0:
            continue
        unit = doc["muscles"][name].pop("physiology")
        where = ", ".join(f"{j} = {math.degrees(v):.4g} deg" for j, v in r.shortest.items()
                          if j in model.crossed_joints(name))
        lines.append(
            f"{name}: Hill unit left out (ideal force generator): with a rigid tendon its "
            f"tendon slack length {unit['tendon_slack_length']:.6g} m is not shorter than "
            f"the path at {where}; its values: " + ", ".join(
                f"{k} = {v:.6g}" if isinstance(v, float) else f"{k} = {v}"
                for k, v in unit.items()))
    return lines


def _grouped(notes: list[str]) -> list[str]:
    """Notes that say the same of several components, said once with their names."""
    import re

    groups: dict[tuple[str, str], list[str]] = {}
    out: list[str | tuple[str, str]] = []
    for n in notes:
        m = re.match(r"^(\w+) '([^']*)': (.*)$", n)
        if m is None:
            out.append(n)
            continue
        key = (m.group(1), m.group(3))
        if key not in groups:
            groups[key] = []
            out.append(key)
        groups[key].append(m.group(2))
    lines = []
    for item in out:
        if isinstance(item, str):
            lines.append(item)
        else:
            names = groups[item]
            lines.append(f"{item[0]} '{names[0]}': {item[1]}" if len(names) == 1 else
                         f"{item[0]}s {', '.join(names)}: {item[1]}")
    return lines


def _double(component, name: str) -> float | None:
    """The value of a component's double property ``name``, or None without one."""
    import opensim as osim

    try:
        return float(osim.PropertyHelper.getValueDouble(component.getPropertyByName(name)))
    except RuntimeError:
        return None


#: DeGrooteFregly2016Muscle's curve parameters symbio's DeGroote2016 curves take at their
def _marker_name(name: str) -> str:
    """An OpenSim marker name as a symbio name: other characters become '_'."""
    out = "".join(c if (c.isascii() and (c.isalnum() or c == "_")) else "_" for c in name)
    return out if out[:1].isalpha() else f"m_{out}"


def _kind(component) -> str:
    return component.getConcreteClassName()


def _function(osim, fn, what: str):
    """An OpenSim Function of one coordinate as a symbio AngleFunction: Constant,
    LinearFunction (a two-knot spline: a line), SimmSpline, and a MultiplierFunction of
    those; anything else is an OsimImportError naming it."""
    from symbio.model.functions import Constant, SimmSpline

    kind = fn.getConcreteClassName()
    if kind == "Constant":
        return Constant(float(osim.Constant.safeDownCast(fn).getValue()))
    if kind == "LinearFunction":
        lf = osim.LinearFunction.safeDownCast(fn)
        a, b = float(lf.getSlope()), float(lf.getIntercept())
        return Constant(b) if a == 0 else SimmSpline((0.0, 1.0), (b, a + b))
    if kind == "SimmSpline":
        sp = osim.SimmSpline.safeDownCast(fn)
        n = sp.getSize()
        return SimmSpline(tuple(float(sp.getX(i)) for i in range(n)),
                          tuple(float(sp.getY(i)) for i in range(n)))
    if kind == "MultiplierFunction":
        mf = osim.MultiplierFunction.safeDownCast(fn)
        return _function(osim, mf.getFunction(), what).scaled(float(mf.getScale()))
    raise OsimImportError(f"{what}: a {kind} is not read (Constant, LinearFunction, "
                          "SimmSpline and MultiplierFunction are)")


def _affine(fn, a: float, b: float):
    """a·f + b (a constant shift moves a spline's values: its coefficients follow)."""
    from symbio.model.functions import Constant, SimmSpline

    if isinstance(fn, Constant):
        return Constant(a * fn.c + b)
    return SimmSpline(fn.x, tuple(a * v + b for v in fn.y))


def _location_at0(jd: dict) -> tuple[float, float]:
    from symbio.model.functions import parse_function

    loc = jd["location"]
    return (float(parse_function(loc["xi"], "xi").value(0.0)),
            float(parse_function(loc["eta"], "eta").value(0.0)))


def _custom_joint(osim, j, what: str) -> dict[str, Any]:
    """A planar CustomJoint: one rotation about z that is its coordinate (slope 1), and
    translations in x and y — {"rotation": coordinate, "x": f, "y": f} with f a function of
    that coordinate (a moving hinge: the knee) or None, or {"floating": (tx, ty)} when both
    translations are coordinates of their own (a planar free joint on ground)."""
    st = j.getSpatialTransform()
    cset = {j.get_coordinates(k).getName(): j.get_coordinates(k)
            for k in range(j.numCoordinates())}
    rotation = None
    trans: dict[str, Any] = {}
    own: dict[str, Any] = {}
    for i in range(6):
        ax = st.getTransformAxis(i)
        axis = tuple(round(float(v), 12) for v in _vec(ax.getAxis()))
        names = ax.getCoordinateNamesInArray()
        cnames = [names.get(k) for k in range(names.getSize())]
        fn = ax.get_function()
        awhat = f"{what} {ax.getName()}"
        if len(cnames) > 1:
            raise OsimImportError(f"{awhat}: a function of {len(cnames)} coordinates")
        if i < 3:  # rotations
            if not cnames:
                value = _function(osim, fn, awhat)
                if not (value.is_constant and value.value(0.0) == 0.0):
                    raise OsimImportError(f"{awhat}: a fixed rotation is not read")
                continue
            if axis != (0.0, 0.0, 1.0) or rotation is not None:
                raise OsimImportError(f"{awhat}: rotates about {axis}; a planar joint turns "
                                      "about z only, once")
            lin = osim.LinearFunction.safeDownCast(fn)
            if lin is None or lin.getSlope() != 1.0 or lin.getIntercept() != 0.0:
                raise OsimImportError(f"{awhat}: the rotation must equal its coordinate "
                                      "(LinearFunction 1, 0)")
            rotation = cset[cnames[0]]
            continue
        key = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}.get(axis)
        if key is None:
            raise OsimImportError(f"{awhat}: translation axis {axis} is not x, y or z")
        if not cnames:
            value = _function(osim, fn, awhat)
            if key != "z" and value.value(0.0) != 0.0:
                trans[key] = value
            continue
        if key == "z":
            raise OsimImportError(f"{awhat}: translates out of the plane")
        lin = osim.LinearFunction.safeDownCast(fn)
        if rotation is not None and cnames[0] == rotation.getName() or (
                rotation is None and lin is None):
            trans[key] = _function(osim, fn, awhat)
            trans[key + "_coordinate"] = cnames[0]
        elif lin is not None and lin.getSlope() == 1.0 and lin.getIntercept() == 0.0:
            own[key] = cset[cnames[0]]
        else:
            trans[key] = _function(osim, fn, awhat)
            trans[key + "_coordinate"] = cnames[0]
    if rotation is None:
        raise OsimImportError(f"{what}: no rotation about z (a joint without one is not read)")
    for key in ("x", "y"):
        cn = trans.pop(key + "_coordinate", None)
        if cn is not None and cn != rotation.getName():
            raise OsimImportError(f"{what}: its {key} translation is a function of "
                                  f"'{cn}', not of its rotation '{rotation.getName()}'")
    if own:
        if set(own) != {"x", "y"} or trans:
            raise OsimImportError(f"{what}: translates with coordinates of its own along "
                                  f"{sorted(own)} only; a planar free joint takes both x and y")
        return {"rotation": rotation, "x": None, "y": None, "floating": (own["x"], own["y"])}
    return {"rotation": rotation, "x": trans.get("x"), "y": trans.get("y")}


def _external_loads(path: str | Path, name) -> dict[str, dict[str, Any]]:
    """``[external_loads.NAME]`` of the ExternalForces of an OpenSim ExternalLoads file:
    each on the segment its body is lumped into (``applied_to`` keeps OpenSim's body)."""
    from symbio.motion.formats.external_loads import _applies, _parse, _text

    data = Path(path).read_bytes()
    root = _parse(data, str(path))
    out: dict[str, dict[str, Any]] = {}
    for f in root.iter("ExternalForce"):
        if not _applies(f):
            continue
        fname = _name(f.get("name", ""), f"ExternalForce '{f.get('name', '')}'")
        body = _text(f, "applied_to_body", "") or ""
        seg = name(body)
        entry: dict[str, Any] = {"body": seg}
        if seg != body:
            entry["applied_to"] = body
        out[fname] = entry
    return out


#: defaults (a muscle with other values is read with these, and a note says so)
DE_GROOTE_DEFAULTS = {"passive_fiber_strain_at_one_norm_force": 0.6,
                      "tendon_strain_at_one_norm_force": 0.049, "active_force_width_scale": 1.0,
                      "fiber_damping": 0.0}


#: Thelen2003Muscle's curve parameters symbio's Thelen2003 curves take at their defaults
THELEN_DEFAULTS = {"FmaxMuscleStrain": 0.6, "KshapeActive": 0.45, "KshapePassive": 5.0,
                   "Af": 0.25, "Flen": 1.4, "fv_linear_extrap_threshold": 0.95}


def _hill_unit(osim, mus, what: str, notes: list[str]) -> dict[str, Any]:
    """A muscle's ``[muscles.NAME.physiology]`` table: F₀, fibre and tendon lengths,
    pennation, v_max, the activation time constants and a_min (its min control), read
    with a rigid tendon and De Groote et al. (2016) curves (Thelen 2003 curves for a
    Thelen2003Muscle), with a note for what that changes (another curve family, compliant
    tendon, non-default curve shapes)."""
    unit: dict[str, Any] = {
        "max_isometric_force": float(mus.getMaxIsometricForce()),
        "optimal_fiber_length": float(mus.getOptimalFiberLength()),
        "tendon_slack_length": float(mus.getTendonSlackLength()),
        "pennation_angle": float(mus.getPennationAngleAtOptimalFiberLength()),
        "max_contraction_velocity": float(mus.getMaxContractionVelocity()),
    }
    for key, prop in (("activation_time", "activation_time_constant"),
                      ("deactivation_time", "deactivation_time_constant")):
        value = _double(mus, prop)
        if value is not None and value > 0:
            unit[key] = value
    a_min = float(mus.getMinControl())
    if math.isfinite(a_min) and 0 <= a_min <= 0.99:
        unit["min_activation"] = a_min
    kind = mus.getConcreteClassName()
    if kind == "DeGrooteFregly2016Muscle":
        dg = osim.DeGrooteFregly2016Muscle.safeDownCast(mus)
        unit["passive_force"] = not bool(dg.get_ignore_passive_fiber_force())
        odd = [f"{p} = {_double(mus, p):g}" for p, v in DE_GROOTE_DEFAULTS.items()
               if _double(mus, p) is not None and _double(mus, p) != v]
        if odd:
            notes.append(f"{what}: read with symbio's De Groote curves at their defaults, not "
                         f"its {', '.join(odd)}")
    elif kind == "Thelen2003Muscle":
        unit["curves"] = "Thelen2003"
        odd = [f"{p} = {_double(mus, p):g}" for p, v in THELEN_DEFAULTS.items()
               if _double(mus, p) is not None and _double(mus, p) != v]
        if odd:
            notes.append(f"{what}: read with symbio's Thelen curves at their defaults, not "
                         f"its {', '.join(odd)}")
    else:
        notes.append(f"{what}: its parameters read into a rigid-tendon unit with De Groote "
                     f"et al. (2016) curves (symbio has no {kind} curves)")
    if not mus.get_ignore_tendon_compliance():
        notes.append(f"{what}: its compliant tendon is read as rigid (symbio's Hill units "
                     "have rigid tendons)")
    return unit


def _points(path: dict) -> list[dict]:
    return [path["origin"], *path.get("via", []), path["insertion"]]


def _fit(osim, om, state, doc, coords, paths, posture) -> list[str]:
    """Replace points paths by fitted effective paths where possible; the report lines."""
    from symbio.model import ModelError
    from symbio.model.parse import build_model

    model = build_model(copy.deepcopy(doc))
    lines = []
    for mname, gp in paths.items():
        crossed = model.crossed_joints(mname)
        crossings = {}
        keep = None
        for jn in crossed:
            lo, hi = doc["joints"][jn]["range"]
            theta = np.linspace(lo, hi, N_SAMPLES)
            r = []
            for th in theta:
                for cn, c in coords.items():
                    c.setValue(state, posture[cn] if cn != jn else float(th), False)
                om.realizePosition(state)
                r.append(gp.computeMomentArm(state, coords[jn]))
            alpha = 180.0 - np.degrees(theta)
            r_mm = np.array(r) * 1e3
            coeffs = np.polyfit(alpha, r_mm, 3)
            err = np.polyval(coeffs, alpha) - r_mm
            emax, erms = float(np.max(np.abs(err))), float(np.sqrt(np.mean(err**2)))
            lines.append(f"fit {mname} {jn}: max {emax:.4g} mm, RMS {erms:.4g} mm")
            fine = np.polyval(coeffs, np.linspace(alpha.min(), alpha.max(), 1001))
            if not (fine.min() > 0 or fine.max() < 0):
                keep = (
                    f"{mname}: fitted moment arm about {jn} changes sign within the range "
                    f"({fine.min():.3g}..{fine.max():.3g} mm); kept its points path"
                )
                break
            sign = 1.0 if fine.min() > 0 else -1.0
            crossings[jn] = {
                "action": "flexor" if sign > 0 else "extensor",
                "moment_arm": {
                    "variable": "included_angle",
                    "degree": 3,
                    "variable_unit": "deg",
                    "unit": "mm",
                    "coefficients": [float(sign * c) for c in coeffs],
                },
                "_err": (emax, erms),
            }
        if keep is None:
            path = doc["muscles"][mname]["path"]
            eff = {
                "type": "effective",
                "origin": path["origin"],
                "insertion": {"body": path["insertion"]["body"]},
                "joints": {
                    jn: {k: v for k, v in c.items() if k != "_err"} for jn, c in crossings.items()
                },
            }
            if "physiology" in doc["muscles"][mname]:
                # a Hill unit needs the physical length: l0 is OpenSim's with the crossed
                # joints at θ = 0 (the rest at the reference posture)
                for cn, c in coords.items():
                    c.setValue(state, 0.0 if cn in crossed else posture[cn], False)
                om.realizePosition(state)
                eff["l0"] = float(gp.getLength(state))
            trial = copy.deepcopy({k: v for k, v in doc.items() if k != "_fit"})
            trial["muscles"][mname]["path"] = eff
            try:
                build_model(copy.deepcopy(trial))
            except ModelError as exc:
                keep = f"{mname}: effective path impossible ({exc}); kept its points path"
            else:
                doc["muscles"][mname]["path"] = eff
                doc.setdefault("_fit", {})[mname] = {jn: c["_err"] for jn, c in crossings.items()}
        if keep is not None:
            lines.append(keep)
    return lines


def write_toml(
    doc: dict, notes: list[str], source: str | Path, out: str | Path, *, check=None
) -> None:
    """Write the document as TOML with a header and fit errors as comments, atomically;
    ``check`` (called with the text, raising when it is not a valid model) runs before the
    file replaces ``out``, so that a failed import leaves the old file as it was."""
    import tomlkit

    from symbio.atomic import write_text

    d = copy.deepcopy(doc)
    fits = d.pop("_fit", {})
    out_doc = tomlkit.document()
    out_doc.add(
        tomlkit.comment(
            f"Imported from the OpenSim model {_one_line(source)} by symbio import-osim."
        )
    )
    out_doc.add(tomlkit.comment("Units are SI (m, kg, kg m^2, rad, m^2, Pa) unless stated."))
    for n in notes:
        out_doc.add(tomlkit.comment(_one_line(n)))
    out_doc.add(tomlkit.nl())
    for key in ("model", "support", "segments", "joints"):
        out_doc[key] = d[key]
    mt = tomlkit.table(is_super_table=True)
    for mname, m in d["muscles"].items():
        fit = fits.get(mname)
        t = tomlkit.table()
        t["pcsa"] = m["pcsa"]
        path = m["path"]
        pt = tomlkit.table()
        for k, v in path.items():
            if k == "joints":
                jt = tomlkit.table(is_super_table=True)
                for jn, c in v.items():
                    ct = tomlkit.table()
                    ct["action"] = c["action"]
                    arm = tomlkit.inline_table()
                    arm.update(c["moment_arm"])
                    ct["moment_arm"] = arm
                    if fit:
                        emax, erms = fit[jn]
                        ct.comment(
                            f"cubic fit of OpenSim's moment arm: max {emax:.4g} mm, "
                            f"RMS {erms:.4g} mm"
                        )
                    jt[jn] = ct
                pt["joints"] = jt
            elif isinstance(v, dict):
                it = tomlkit.inline_table()
                it.update(v)
                pt[k] = it
            elif isinstance(v, list):
                arr = tomlkit.array()
                for p in v:
                    it = tomlkit.inline_table()
                    it.update(p)
                    arr.append(it)
                pt[k] = arr
            else:
                pt[k] = v
        t["path"] = pt
        if "physiology" in m:
            ph = tomlkit.table()
            ph.update(m["physiology"])
            t["physiology"] = ph
        mt[mname] = t
    out_doc["muscles"] = mt
    if "external_loads" in d:
        el = tomlkit.table(is_super_table=True)
        for n, v in d["external_loads"].items():
            t = tomlkit.table()
            t.update(v)
            el[n] = t
        out_doc["external_loads"] = el
    if "markers" in d:
        mk = tomlkit.table()
        for n, v in d["markers"].items():
            it = tomlkit.inline_table()
            it.update(v)
            mk[n] = it
        out_doc["markers"] = mk
    text = tomlkit.dumps(out_doc)
    if check is not None:
        check(text)
    write_text(out, text)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m symbio.opensim.importer",
        description="read a planar OpenSim model into a symbio model file",
    )
    ap.add_argument("file", help="OpenSim model (.osim)")
    ap.add_argument("out", help="symbio model to write (.toml)")
    ap.add_argument("--fit-moment-arms", action="store_true")
    ap.add_argument(
        "--sigma-max",
        type=float,
        default=SIGMA_MAX_DEFAULT / 1e6,
        help="σ_max [MPa] for pcsa = F_max/σ_max (default 0.75)",
    )
    ap.add_argument("--support-name", default="ground")
    ap.add_argument("--loads", default=None,
                    help="an OpenSim ExternalLoads file whose forces the model declares")
    args = ap.parse_args(argv)
    if not (args.sigma_max > 0 and math.isfinite(args.sigma_max)):
        print("symbio: error: --sigma-max must be a positive number (MPa)", file=sys.stderr)
        return 2
    try:
        doc, notes = read_osim(
            args.file, args.sigma_max * 1e6, args.support_name, args.fit_moment_arms,
            loads_file=args.loads,
        )
    except OsimImportError as exc:
        print(f"symbio: error: {args.file}: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # OpenSim cannot read the file
        print(f"symbio: error: {args.file}: OpenSim: {exc}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bad --loads file (MotionError) or what it declares
        from symbio.model import ModelError
        from symbio.motion.errors import MotionError

        if not isinstance(exc, (ModelError, MotionError)):
            raise
        print(f"symbio: error: {exc}", file=sys.stderr)
        return 2
    from symbio.model import ModelError, loads_model

    def check(text: str) -> None:
        loads_model(text, file=str(args.out), base_dir=Path(args.out).parent)

    try:
        write_toml(doc, notes, Path(args.file).name, args.out, check=check)
    except ModelError as exc:  # not written: the old file, if any, is left as it was
        print(f"symbio: error: the imported model is invalid: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"symbio: error: cannot write {args.out}: {exc}", file=sys.stderr)
        return 2
    for n in notes:
        print(n)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
