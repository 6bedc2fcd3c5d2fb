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

    # --- joints: PinJoints about z ------------------------------------------------------
    joints: dict[str, dict[str, Any]] = {}
    offset: dict[str, np.ndarray] = {ground: np.zeros(3)}  # body origin → proximal joint
    jset = om.getJointSet()
    raw_joints = []
    for i in range(jset.getSize()):
        j = jset.get(i)
        kind = j.getConcreteClassName()
        what = f"{kind} '{j.getName()}'"
        _name(j.getName(), what)
        if kind != "PinJoint":
            raise OsimImportError(f"{what}: only PinJoints (about z) are planar")
        pbody, pt = _frame_in_body(osim, j.getParentFrame(), what)
        cbody, ct = _frame_in_body(osim, j.getChildFrame(), what)
        _check_plane(pt, f"{what} parent frame")
        _check_plane(ct, f"{what} child frame")
        if cbody in offset:
            raise OsimImportError(f"{what}: body '{cbody}' has more than one parent joint")
        if cbody == ground:
            raise OsimImportError(f"{what}: ground cannot be a joint's child")
        offset[cbody] = ct
        raw_joints.append((j, pbody, pt, cbody))
    bset = om.getBodySet()
    for i in range(bset.getSize()):
        _name(bset.get(i).getName(), f"Body '{bset.get(i).getName()}'")
        if bset.get(i).getName() not in offset:
            raise OsimImportError(f"Body '{bset.get(i).getName()}' has no parent joint")

    def local(body: str, p: np.ndarray, what: str) -> list[float]:
        _check_plane(p, what)
        if body == ground:
            return [float(p[0]), float(p[1])]
        q = p - offset[body]
        return [float(-q[1]), float(q[0])]

    def name(body: str) -> str:
        return support_name if body == ground else body

    coords = {}
    posture: dict[str, float] = {}
    for j, pbody, pt, cbody in raw_joints:
        c = j.get_coordinates(0)
        coords[j.getName()] = c
        posture[j.getName()] = float(c.getDefaultValue())
        joints[j.getName()] = {
            "parent": name(pbody),
            "child": cbody,
            "at": local(pbody, pt, f"PinJoint '{j.getName()}'"),
            "range": [float(c.getRangeMin()), float(c.getRangeMax())],
        }
        if c.getName() != j.getName():  # motion files name the coordinate: keep its name
            from symbio.model.names import is_name

            if is_name(c.getName()):
                joints[j.getName()]["coordinates"] = [c.getName()]
            else:
                notes.append(
                    f"coordinate {_one_line(c.getName())!r} of PinJoint '{j.getName()}' is not "
                    "a name symbio reads (its motion columns need --map)"
                )

    # --- markers -----------------------------------------------------------------------
    markers: dict[str, dict[str, Any]] = {}
    mset = om.getMarkerSet()
    for i in range(mset.getSize()):
        mk = mset.get(i)
        what = f"Marker '{mk.getName()}'"
        _name(mk.getName(), what)
        body, t = _frame_in_body(osim, mk.getParentFrame(), what)
        p = t + np.array(_vec(mk.get_location()))
        markers[mk.getName()] = {"body": name(body), "at": local(body, p, what)}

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
            raise OsimImportError(f"{what}: wrapping surfaces are not supported (not planar)")
        pps = gp.getPathPointSet()
        pts = []
        for k in range(pps.getSize()):
            pp = pps.get(k)
            pkind = pp.getConcreteClassName()
            pwhat = f"{what} point {pkind} '{pp.getName()}'"
            if pkind != "PathPoint":
                raise OsimImportError(
                    f"{pwhat}: conditional and moving path points are not supported"
                )
            body, t = _frame_in_body(osim, pp.getParentFrame(), pwhat)
            loc = t + np.array(_vec(osim.PathPoint.safeDownCast(pp).get_location()))
            pts.append({"body": name(body), "at": local(body, loc, pwhat)})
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

    # --- segments ----------------------------------------------------------------------
    segments: dict[str, dict[str, Any]] = {}
    for i in range(bset.getSize()):
        b = bset.get(i)
        bn = b.getName()
        what = f"Body '{bn}'"
        com = local(bn, np.array(_vec(b.getMassCenter())), f"{what} mass_center")
        children = [np.hypot(*jd["at"]) for jd in joints.values() if jd["parent"] == bn]
        if children:
            length = max(children)
        else:
            xs = [
                p["at"][0] for m in muscles.values() for p in _points(m["path"]) if p["body"] == bn
            ]
            xs += [mk["at"][0] for mk in markers.values() if mk["body"] == bn]
            length = max(xs, default=0.0)
            if not length > 0:
                length = 2 * com[0]
                notes.append(f"segment {bn}: no distal point; length taken as 2 ξ_C")
        segments[bn] = {
            "mass": float(b.getMass()),
            "length": float(length),
            "com": com,
            "inertia": float(b.getInertia().getMoments().get(2)),
        }

    doc: dict[str, Any] = {
        "model": {
            "name": om.getName(),
            "title": f"Imported from OpenSim model {Path(osim_file).name}",
            "gravity": -g[1],
            "stress_min": smin,
            "stress_max": sigma_max,
            "reference_posture": posture,
        },
        "support": {"name": support_name, "motion": "fixed", "position": [0.0, 0.0]},
        "segments": segments,
        "joints": joints,
        "muscles": muscles,
    }
    if markers:
        doc["markers"] = markers
    if fit:
        notes += _fit(osim, om, state, doc, coords, paths, posture)
    return doc, notes


def _double(component, name: str) -> float | None:
    """The value of a component's double property ``name``, or None without one."""
    import opensim as osim

    try:
        return float(osim.PropertyHelper.getValueDouble(component.getPropertyByName(name)))
    except RuntimeError:
        return None


#: DeGrooteFregly2016Muscle's curve parameters symbio's DeGroote2016 curves take at their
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
    args = ap.parse_args(argv)
    if not (args.sigma_max > 0 and math.isfinite(args.sigma_max)):
        print("symbio: error: --sigma-max must be a positive number (MPa)", file=sys.stderr)
        return 2
    try:
        doc, notes = read_osim(
            args.file, args.sigma_max * 1e6, args.support_name, args.fit_moment_arms
        )
    except OsimImportError as exc:
        print(f"symbio: error: {args.file}: {exc}", file=sys.stderr)
        return 2
    except RuntimeError as exc:  # OpenSim cannot read the file
        print(f"symbio: error: {args.file}: OpenSim: {exc}", file=sys.stderr)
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
