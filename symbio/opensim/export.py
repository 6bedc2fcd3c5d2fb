"""Write a symbio :class:`~symbio.model.Model` as an OpenSim model (.osim).

Mapping (../shared/DESIGN.md conventions):

- The support S0 is OpenSim's ground. A *fixed* support sits at ``support.position``; a
  *prescribed* support is fixed at its nominal ``position`` (OpenSim sees no support
  motion; a warning says so). Support points are global (x, y) offsets from its origin.
- A segment is a Body whose frame has its origin at the proximal joint and hangs along −y:
  a local point (ξ, η) is the body-frame point (η, −ξ, 0). Mass, CoM and the inertia about
  the CoM (Izz = J_C; Ixx = Iyy = a small positive value, irrelevant in the plane).
- A joint is a PinJoint about z whose coordinate (named like the joint) is the relative
  angle θ = φ_child − φ_parent, counter-clockwise positive as in symbio, with the joint's
  range as coordinate range.
- A muscle whose path is straight lines through body points (a ``points`` path: any path
  whose ``as_path_points()`` is not None) becomes a PathActuator (``path_actuator``,
  default) with optimal force A·σ_max and control range [σ_min/σ_max, 1], so force =
  control·A·σ_max and control = σ/σ_max; or a rigid-tendon Millard2012EquilibriumMuscle
  (``rigid_tendon``) with max isometric force A·σ_max, optimal fibre length = the path
  length at the reference posture and a short tendon slack length (an approximation:
  symbio's muscles have no force–length–velocity relations). A muscle with a Hill unit
  (``[muscles.NAME.physiology]``) is written as a rigid-tendon DeGrooteFregly2016Muscle
  with its parameters instead, whatever ``muscle_kind`` (a Thelen2003Muscle for Thelen
  curves, its tendon compliant: OpenSim 4.6 cannot make it rigid). Muscles with other paths
  (``effective``) are SKIPPED, with a warning listing them (OpenSim has no equivalent of a
  prescribed moment-arm polynomial).
- Markers become OpenSim Markers on their body (same frame mapping).
- Gravity is (0, −g, 0); point masses are added to their segment (mass, CoM, inertia
  combined); constant external loads are not exported (warning).
"""

from __future__ import annotations

import argparse
import errno
import math
import os
import sys
import warnings
from pathlib import Path

from symbio.geometry.constants import ModelConstants
from symbio.geometry.posture import path_length
from symbio.model import Model, Point, load_model

MUSCLE_KINDS = ("path_actuator", "rigid_tendon")

#: Ixx = Iyy of every body [kg m²]: out-of-plane inertia, irrelevant for a planar model
OUT_OF_PLANE_INERTIA = 1e-4

#: tendon slack length of ``rigid_tendon`` muscles, as a fraction of the path length
TENDON_FRACTION = 0.01


def no_log_file() -> None:
    """Stop OpenSim writing ``opensim.log`` into the working directory."""
    import opensim as osim

    try:
        osim.Logger.removeFileSink()
    except AttributeError:  # older OpenSim
        pass


def osim_body_point(model: Model, point: Point) -> tuple[float, float, float]:
    """The OpenSim frame coordinates of a symbio body point: (η, −ξ, 0) on a segment,
    (x_S + x, y_S + y, 0) on the support (= ground)."""
    return _frame_point(model, point.body, point.at)


def _frame_point(model: Model, body: str, at) -> tuple[float, float, float]:
    if body == model.support.name:
        x0, y0 = model.support.position
        return (float(x0 + at[0]), float(y0 + at[1]), 0.0)
    xi, eta = at
    return (float(eta), float(-xi), 0.0)


def export_osim(model: Model, path: str | Path, muscle_kind: str = "path_actuator") -> list[str]:
    """Write ``model`` as an .osim file at ``path``; return the names of the skipped
    muscles (those whose paths are not path points: effective paths). Imports
    ``opensim``: do not call it in a process that has imported casadi (use
    ``python -m symbio.opensim.export``)."""
    import opensim as osim

    no_log_file()  # before anything logs (every entry point does so: no opensim.log in cwd)
    if muscle_kind not in MUSCLE_KINDS:
        raise ValueError(f"muscle_kind {muscle_kind!r}: expected one of {', '.join(MUSCLE_KINDS)}")
    moving = [j.name for j in model.joints if j.location is not None]
    if moving:  # a PinJoint at the centre's θ = 0 place would be a different model
        raise ValueError(
            f"joint(s) {', '.join(moving)} have a moving centre (a location that is a "
            "function of the angle); the export writes PinJoints only: export the original "
            "OpenSim model instead")
    om = osim.Model()
    om.setName(model.name)
    om.setGravity(osim.Vec3(0.0, -model.gravity, 0.0))
    if model.support.motion == "prescribed":
        warnings.warn(
            f"support {model.support.name!r} is prescribed; exported fixed at its nominal "
            f"position {tuple(model.support.position)} (OpenSim sees no support motion)",
            stacklevel=2,
        )
    if model.loads:
        warnings.warn(f"{len(model.loads)} external load(s) not exported", stacklevel=2)

    bodies = {model.support.name: om.getGround()}
    constants = ModelConstants.numeric(model)
    for seg in model.segments:
        m, xi, eta, j = constants.lumped_inertia(seg.name)
        c = (xi, eta)
        body = osim.Body(
            seg.name,
            m,
            osim.Vec3(*_frame_point(model, seg.name, c)),
            osim.Inertia(OUT_OF_PLANE_INERTIA, OUT_OF_PLANE_INERTIA, j),
        )
        om.addBody(body)
        bodies[seg.name] = body
    for seg in model.segments:  # topological order: parents first
        jt = model.parent_joint(seg.name)
        zero = osim.Vec3(0.0, 0.0, 0.0)
        pin = osim.PinJoint(
            jt.name,
            bodies[jt.parent],
            osim.Vec3(*_frame_point(model, jt.parent, jt.at)),
            zero,
            bodies[seg.name],
            zero,
            zero,
        )
        coord = pin.updCoordinate()
        coord.setName(jt.name)
        coord.setRangeMin(float(jt.range[0]))
        coord.setRangeMax(float(jt.range[1]))
        coord.setDefaultValue(float(model.reference_posture.get(jt.name, 0.0)))
        om.addJoint(pin)

    skipped = [mu.name for mu in model.muscles if mu.path.as_path_points() is None]
    if skipped:
        kinds = " or ".join(sorted({model.muscle(n).path.type for n in skipped}))
        warnings.warn(
            f"muscles with {kinds} paths not exported (no OpenSim equivalent): "
            f"{', '.join(skipped)}",
            stacklevel=2,
        )
    ref = {jt.name: model.reference_posture.get(jt.name, 0.0) for jt in model.joints}
    for mu in model.muscles:
        points = mu.path.as_path_points()
        if points is None:
            continue
        f_max = mu.pcsa * mu.stress_max
        if not math.isfinite(f_max):
            raise ValueError(f"muscle {mu.name}: stress_max must be finite to export it")
        if mu.physiology is not None and type(mu.physiology.curves).__name__ == "Thelen2003":
            act = _thelen(osim, mu)
        elif mu.physiology is not None:
            act = _de_groote(osim, mu)
        elif muscle_kind == "path_actuator":
            act = osim.PathActuator()
            act.setName(mu.name)
            act.setOptimalForce(f_max)
            act.setMinControl(mu.stress_min / mu.stress_max)
            act.setMaxControl(1.0)
        else:
            length = path_length(model, ref, mu)
            act = osim.Millard2012EquilibriumMuscle(
                mu.name, f_max, length * (1 - TENDON_FRACTION), length * TENDON_FRACTION, 0.0
            )
            act.set_ignore_tendon_compliance(True)
            act.setMinControl(mu.stress_min / mu.stress_max)
            act.setMaxControl(1.0)
        for k, p in enumerate(points):
            act.addNewPathPoint(
                f"{mu.name}_p{k}", bodies[p.body], osim.Vec3(*osim_body_point(model, p))
            )
        om.addForce(act)

    for mk in model.markers:
        loc = osim.Vec3(*_frame_point(model, mk.body, mk.at))
        om.addMarker(osim.Marker(mk.name, bodies[mk.body], loc))

    om.finalizeConnections()
    om.initSystem()
    _print_model(om, path)
    return skipped


def _de_groote(osim, mu):
    """A muscle with a Hill unit as OpenSim's DeGrooteFregly2016Muscle: rigid tendon, no
    activation dynamics (static optimization needs neither), control range [a_min, 1]."""
    unit = mu.physiology
    act = osim.DeGrooteFregly2016Muscle()
    act.setName(mu.name)
    act.set_max_isometric_force(unit.max_isometric_force)
    act.set_optimal_fiber_length(unit.optimal_fiber_length)
    act.set_tendon_slack_length(unit.tendon_slack_length)
    act.set_pennation_angle_at_optimal(unit.pennation_angle)
    act.set_max_contraction_velocity(unit.max_contraction_velocity)
    act.set_activation_time_constant(unit.activation_time)
    act.set_deactivation_time_constant(unit.deactivation_time)
    act.set_passive_fiber_strain_at_one_norm_force(unit.curves.passive_strain)
    act.set_tendon_strain_at_one_norm_force(unit.curves.tendon_strain)
    act.set_ignore_passive_fiber_force(not unit.passive_force)
    act.set_ignore_tendon_compliance(True)
    act.set_ignore_activation_dynamics(True)
    act.setMinControl(unit.min_activation)
    act.setMaxControl(1.0)
    return act


def _thelen(osim, mu):
    """A muscle with Thelen (2003) curves as OpenSim's Thelen2003Muscle. OpenSim 4.6 cannot
    make its tendon rigid (nor skip its activation dynamics): it keeps its compliant tendon,
    which OpenSim's static optimization ignores (it takes the rigid-tendon force). OpenSim
    bounds its activation below by 0.01: a smaller a_min is raised to it, with a warning."""
    unit = mu.physiology
    act = osim.Thelen2003Muscle(mu.name, unit.max_isometric_force, unit.optimal_fiber_length,
                                unit.tendon_slack_length, unit.pennation_angle)
    act.setMaxContractionVelocity(unit.max_contraction_velocity)
    act.setActivationTimeConstant(unit.activation_time)
    act.setDeactivationTimeConstant(unit.deactivation_time)
    a_min = unit.min_activation
    if a_min < 0.01:
        warnings.warn(f"muscle {mu.name}: OpenSim's Thelen2003Muscle needs an activation of "
                      f"at least 0.01; its a_min {a_min:g} is exported as 0.01", stacklevel=3)
        a_min = 0.01
    act.setMinimumActivation(a_min)
    act.setMinControl(a_min)
    act.setMaxControl(1.0)
    return act


def _print_model(om, path: str | Path) -> None:
    """``om.printToXML`` into a temporary sibling of ``path``, renamed into place once it
    is complete (OpenSim gives no errno: a failed or short write is an OSError naming
    ``path``)."""
    from symbio.atomic import replacing_path

    with replacing_path(path, suffix=".osim") as tmp:
        open(tmp, "xb").close()  # a missing folder, no permission, ...: a real errno here
        try:
            ok = om.printToXML(str(tmp))
        except RuntimeError as exc:  # OpenSim's exceptions
            detail = " ".join(str(exc).split())
            raise OSError(
                errno.EIO, f"OpenSim could not write the model (disk full?): {detail}",
                os.fspath(path),
            ) from None
        with open(tmp, "rb") as fh:
            fh.seek(max(0, os.fstat(fh.fileno()).st_size - 64))
            complete = fh.read().rstrip().endswith(b"</OpenSimDocument>")
        if ok is False or not complete:
            raise OSError(
                errno.EIO, "OpenSim wrote an incomplete model (disk full?)", os.fspath(path)
            )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m symbio.opensim.export",
        description="write a symbio model as an OpenSim .osim file",
    )
    ap.add_argument("file", help="symbio model (.toml)")
    ap.add_argument("out", help="OpenSim model to write (.osim)")
    ap.add_argument("--muscle-kind", choices=MUSCLE_KINDS, default="path_actuator")
    args = ap.parse_args(argv)
    model = load_model(args.file)
    no_log_file()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            export_osim(model, args.out, args.muscle_kind)
        except OSError as exc:  # the old file, if any, is left as it was
            print(f"symbio: error: cannot write {args.out}: {exc}", file=sys.stderr)
            return 2
        except ValueError as exc:  # the model holds what the export cannot write
            print(f"symbio: error: {args.file}: {exc}", file=sys.stderr)
            return 2
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
