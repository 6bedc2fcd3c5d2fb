"""The ``points`` path: straight lines through points fixed on bodies — the origin, via
points and the insertion (seed 004, Fig. 2: the origin–insertion model; OpenSim PathPoint).

Length: the sum of the straight pieces. Forces: each piece a → b pulls its two end
points together, +F ŵ at a and −F ŵ at b (ŵ the unit vector from a to b), so the forces
on all bodies sum to zero (the cable is internal). Moment arm about joint J: −∂l/∂θ_J,
computed exactly by turning everything distal to J about the joint centre c_J — a point P
on the distal side moves with ẑ × (P − c_J) per unit θ̇_J::

    −∂l/∂θ_J = −Σ_pieces ŵ · (Ṗ_b − Ṗ_a)

>>> from symbio.model import load_model
>>> m = load_model("upper_limb_oi")
>>> m.muscle("m6").path.type, m.crossed_joints("m6")
('points', ['E'])
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from symbio.model.errors import ModelError, did_you_mean
from symbio.model.functions import parse_function
from symbio.model.paths.base import AppliedForce, Kinematics, Leaf, PathBase, PathGeometry
from symbio.model.reader import Table
from symbio.model.types import ActiveRange, Model, Point, PointMotion

__all__ = ["PointsPath"]


@dataclass(frozen=True)
class PointsPath(PathBase):
    """Origin–insertion path (seed 004, Fig. 2; OpenSim PathPoint): straight lines
    through ``points`` = (origin, *via points, insertion), each fixed on a body."""

    points: tuple[Point, ...]
    type: ClassVar[str] = "points"

    # -- data ----------------------------------------------------------------------------
    @property
    def origin(self) -> Point:
        return self.points[0]

    @property
    def insertion(self) -> Point:
        return self.points[-1]

    @property
    def origin_body(self) -> str:
        return self.points[0].body

    @property
    def insertion_body(self) -> str:
        return self.points[-1].body

    def crossed_joints(self, model: Model) -> list[str]:
        """The union of the joints spanned by the straight pieces, and of the joints that
        move a moving point (its angle changes the length as well), in model order."""
        crossed: list[str] = []
        for a, b in zip(self.points[:-1], self.points[1:], strict=True):
            for j in model.joints_between(a.body, b.body):
                if j not in crossed:
                    crossed.append(j)
        for p in self.points:
            if p.moving is not None and p.moving.joint not in crossed:
                crossed.append(p.moving.joint)
        order = [j.name for j in model.joints]
        return sorted(crossed, key=order.index)

    def body_points(self) -> tuple[Point, ...]:
        return self.points

    def sketch(self, kin: Kinematics, theta: dict[str, float]) -> dict[str, Any]:
        """The line through the points in the path at ``theta`` (a conditional point only
        inside its range; a moving point where its angle puts it)."""
        line = []
        for p in self.points:
            if p.active is not None:
                th = theta.get(p.active.joint, 0.0)
                if not p.active.lo <= th <= p.active.hi:
                    continue
            at = p.at if p.moving is None else p.moving.at(theta.get(p.moving.joint, 0.0))
            line.append(kin.point(p.body, at))
        return {"line": line}

    def as_path_points(self) -> tuple[Point, ...] | None:
        if any(p.active or p.moving or p.z for p in self.points):
            return None  # not plain fixed points in the plane
        return self.points

    # -- model files ---------------------------------------------------------------------
    @classmethod
    def parse(cls, table: Table, model: Model) -> PointsPath:
        """``origin``, optional ``via = [...]`` and ``insertion``, each ``{body, at}``."""
        pts = [_parse_path_point(table.raw("origin"), table.key("origin"), model)]
        for i, v in enumerate(table.array("via", [])):
            pts.append(_parse_path_point(v, f"{table.key('via')}[{i}]", model))
        pts.append(_parse_path_point(table.raw("insertion"), table.key("insertion"), model))
        table.finish()
        for k in (0, len(pts) - 1):
            if pts[k].active is not None:
                raise ModelError("the origin and insertion cannot be conditional",
                                 key=table.key("origin" if k == 0 else "insertion"))
        for k, (a, b) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
            if a.at == b.at and a.body == b.body:
                raise ModelError(
                    f"consecutive path points {k} and {k + 1} coincide; a path piece "
                    "needs two distinct points",
                    key=table.path,
                )
        path = cls(points=tuple(pts))
        if not path.crossed_joints(model):
            raise ModelError(
                "the path crosses no joint (all its points are on one body)", key=table.path
            )
        names = ["origin"] + [f"via[{i}]" for i in range(len(pts) - 2)] + ["insertion"]
        # every piece the path can have: consecutive points, and the pieces that form when
        # the conditional points between two points drop out
        pieces = []
        for k in range(len(pts) - 1):
            for n in range(k + 1, len(pts)):
                pieces.append((k, n))
                if pts[n].active is None:
                    break
        for k, n in pieces:
            a, b = pts[k], pts[n]
            gap, where = math.inf, {}
            for sub in _without(model, pts[k + 1:n]):  # the postures where the piece exists
                g, w = closest_approach(sub, a, b)
                if g < gap:
                    gap, where = g, w
            if gap < MIN_PIECE_LENGTH:
                posture = ", ".join(f"{j} = {math.degrees(v):.4g} deg" for j, v in where.items())
                near = "meet" if gap < 1e-9 else f"come within {gap * 1e3:.3g} mm of each other"
                between = ("" if n == k + 1 else
                           f" (with {', '.join(names[k + 1:n])} out of the path)")
                raise ModelError(
                    f"path points {names[k]} (on {a.body}) and {names[n]} (on {b.body}) "
                    f"{near} inside the joints' ranges (at {posture}){between}: there the "
                    "piece between them has no direction, and the muscle's line of action "
                    "and moment arms are undefined; move one of the points or narrow the "
                    "range",
                    key=table.key(names[n].split("[")[0]),
                )
        return path

    def to_document(self) -> dict[str, Any]:
        d: dict[str, Any] = {"type": self.type, "origin": _point_doc(self.points[0])}
        if len(self.points) > 2:
            d["via"] = [_point_doc(p) for p in self.points[1:-1]]
        d["insertion"] = _point_doc(self.points[-1])
        return d

    def scaled(self, length_factor: Callable[[str], float], model: Model) -> PointsPath:
        return PointsPath(
            tuple(
                Point(p.body, (p.at[0] * length_factor(p.body), p.at[1] * length_factor(p.body)),
                  z=p.z * length_factor(p.body), active=p.active,
                  moving=None if p.moving is None else PointMotion(
                      p.moving.joint, p.moving.xi.scaled(length_factor(p.body)),
                      p.moving.eta.scaled(length_factor(p.body))))
                for p in self.points
            )
        )

    # -- constants and geometry ----------------------------------------------------------
    def constants(
        self, model: Model, name: str, key: str, leaf: Leaf, reference: Kinematics
    ) -> list[tuple[str, Any, Any]]:
        """(body, ξ, η) of the origin ``O``, via points ``V1…`` and insertion ``I``."""
        n = len(self.points)
        names = ["O"] + [f"V{i + 1}" for i in range(n - 2)] + ["I"]
        keys = ["origin"] + [f"via[{i}]" for i in range(n - 2)] + ["insertion"]
        return [
            (pt.body, None, None) if pt.moving is not None else  # functions: numbers
            (
                pt.body,
                leaf(f"{name}_{nm}_xi", f"{key}.path.{kk}.at[0]", pt.at[0], "m", ""),
                leaf(f"{name}_{nm}_eta", f"{key}.path.{kk}.at[1]", pt.at[1], "m", ""),
            )
            for pt, nm, kk in zip(self.points, names, keys, strict=True)
        ]

    def geometry(self, model: Model, kin: Kinematics, c: Any) -> PathGeometry:
        """Length, forces and moment arms. Conditional points make the path a choice
        between the point sets active in each range of their joints' angles (every
        quantity is chosen by the same conditions: ``alg.where``)."""
        alg = kin.alg
        placed = []
        for pt, (body, xi, eta) in zip(self.points, c, strict=True):
            at = (xi, eta) if pt.moving is None else pt.moving.at(kin.relative_angle(
                pt.moving.joint))
            placed.append((pt, body, at, kin.point(body, at)))
        conditional = [k for k, pt in enumerate(self.points) if pt.active is not None]
        crossed = self.crossed_joints(model)
        if not conditional:
            return _straight_pieces(model, kin, placed, crossed)
        if len(conditional) > 3:
            raise ModelError("a path takes at most three conditional points", key="path")
        inside = []
        for k in conditional:
            a = self.points[k].active
            th = kin.relative_angle(a.joint)
            inside.append(alg.within(th, a.lo, a.hi))
        result: PathGeometry | None = None
        # the last combination (all conditional points in) first, then fewer: a chain of
        # choices on the conditions
        for mask in reversed(range(2 ** len(conditional))):
            keep = [k for k in range(len(placed))
                    if k not in conditional or mask >> conditional.index(k) & 1]
            geo = _straight_pieces(model, kin, [placed[k] for k in keep], crossed)
            if result is None:
                result = geo
                continue
            cond = alg.all_of([inside[i] if mask >> i & 1 else alg.negate(inside[i])
                               for i in range(len(conditional))])
            result = _choose(alg, cond, geo, result)
        assert result is not None
        return result


def _straight_pieces(model: Model, kin: Kinematics, placed, crossed) -> PathGeometry:
    """Straight pieces between consecutive placed points (point, body, local, global): a
    piece is as long as the 3-D distance (the points' out-of-plane offsets z are constant),
    and pulls in the plane with the in-plane part of its unit vector."""
    alg = kin.alg
    forces: list[AppliedForce] = []
    length: Any = 0
    arms: dict[str, Any] = {j: 0 for j in crossed}
    for (pa, ba, la, a), (pb, bb, lb, b) in zip(placed[:-1], placed[1:], strict=True):
        delta = alg.sub(b, a)
        dz = pb.z - pa.z
        L = alg.norm(delta) if dz == 0 else alg.sqrt(alg.dot(delta, delta) + dz * dz)
        w = alg.scale(1 / L, delta)
        forces.append(_force(kin, pa, ba, a, la, w))
        forces.append(_force(kin, pb, bb, b, lb, alg.scale(-1, w)))
        length = length + L
        for j in crossed:  # −∂L/∂θ_J = −ŵ · (∂b/∂θ_J − ∂a/∂θ_J)
            va, vb = _rate(model, kin, pa, ba, la, j), _rate(model, kin, pb, bb, lb, j)
            if va is None and vb is None:
                continue
            rel = vb if va is None else (alg.scale(-1, va) if vb is None else alg.sub(vb, va))
            arms[j] = arms[j] - alg.dot(w, rel)
    return PathGeometry(forces, length, arms)


def _force(kin: Kinematics, pt: Point, body: str, r, local, f) -> AppliedForce:
    """The force ``f`` at ``r`` (local coordinates ``local``) on ``body``; a moving point
    also carries its own motion."""
    if pt.moving is None:
        return AppliedForce(body, r, f, local=tuple(local))
    th = kin.relative_angle(pt.moving.joint)
    own = kin.vector(body, (pt.moving.xi.slope(th), pt.moving.eta.slope(th)))
    return AppliedForce(body, r, f, along=own, joint=pt.moving.joint, local=tuple(local))


def _rate(model: Model, kin: Kinematics, pt: Point, body: str, at, joint: str):
    """∂r/∂θ_J of a placed path point (None when it does not move with θ_J): turning
    everything distal to J about its centre (which may itself move), and a moving point's
    own motion on its body."""
    alg = kin.alg
    v = None
    if model.joint(joint).child in model.ancestors(body):
        v = kin.point_rate(body, at, joint)
    if pt.moving is not None and pt.moving.joint == joint:
        th = kin.relative_angle(joint)
        own = (pt.moving.xi.slope(th), pt.moving.eta.slope(th))
        own = kin.vector(body, own)
        v = own if v is None else alg.add(v, own)
    return v


def _choose(alg, cond, a: PathGeometry, b: PathGeometry) -> PathGeometry:
    """``a`` where ``cond`` holds, else ``b`` (forces of both, each zero where not chosen)."""
    forces = [AppliedForce(f.body, f.at, tuple(alg.where(cond, x, 0) for x in f.force),
                           f.along, f.joint, f.local) for f in a.forces]
    forces += [AppliedForce(f.body, f.at, tuple(alg.where(cond, 0, x) for x in f.force),
                            f.along, f.joint, f.local) for f in b.forces]
    arms = {j: alg.where(cond, a.moment_arms[j], b.moment_arms[j]) for j in a.moment_arms}
    return PathGeometry(forces, alg.where(cond, a.length, b.length), arms)


def _without(model: Model, dropped: Sequence[Point]) -> list[Model]:
    """``model`` with its joints' ranges narrowed to the postures where every point of
    ``dropped`` (conditional points) is out of its path — one model per combination of the
    parts of the ranges left (none when a point is always in)."""
    import dataclasses
    import itertools

    if not dropped:
        return [model]
    parts: dict[str, list[tuple[float, float]]] = {}
    for p in dropped:
        j = p.active.joint  # type: ignore[union-attr]
        ranges = parts.get(j, [model.joint(j).range])
        lo, hi = p.active.lo, p.active.hi  # type: ignore[union-attr]
        parts[j] = [r for a, b in ranges for r in ((a, min(b, lo)), (max(a, hi), b))
                    if r[1] > r[0]]
    if any(not r for r in parts.values()):
        return []
    models = []
    for combo in itertools.product(*parts.values()):
        ranges = dict(zip(parts, combo, strict=True))
        joints = tuple(dataclasses.replace(j, range=ranges[j.name]) if j.name in ranges else j
                       for j in model.joints)
        models.append(dataclasses.replace(model, joints=joints))
    return models


#: the closest two consecutive points of a path may come inside the joints' ranges [m]
MIN_PIECE_LENGTH = 1e-6


#: closest_approach results by (support, joints, a, b): a variant file rebuilds its model
#: once per change, and each build checks every piece of every path again
_APPROACHES: dict[tuple, tuple[float, tuple[tuple[str, float], ...]]] = {}
_MAX_APPROACHES = 4096


def closest_approach(model: Model, a: Point, b: Point) -> tuple[float, dict[str, float]]:
    """The smallest distance [m] between body points ``a`` and ``b`` over the ranges of the
    joints between their bodies, and those joint angles θ where it is smallest.

    Only the joints between the two bodies change their distance; it is searched on a grid
    over their ranges, refined around the best point (a coincidence is a sharp minimum, and
    the refinement finds it to far below a micrometre). The result depends on the support
    and the joints (their bodies, positions and ranges) only, and is remembered by them."""
    key = (model.support, model.joints, a, b)
    hit = _APPROACHES.get(key)
    if hit is None:
        gap, where = _closest_approach(model, a, b)
        if len(_APPROACHES) >= _MAX_APPROACHES:
            _APPROACHES.clear()
        hit = _APPROACHES[key] = (gap, tuple(where.items()))
    return hit[0], dict(hit[1])


def _closest_approach(model: Model, a: Point, b: Point) -> tuple[float, dict[str, float]]:
    """:func:`closest_approach`, computed."""
    walk = [j for j, _ in model.walk(a.body, b.body)]
    if not walk:
        return math.dist(a.at, b.at), {}
    lo = np.array([model.joint(j).range[0] for j in walk], float)
    hi = np.array([model.joint(j).range[1] for j in walk], float)
    n = max(5, int(round(20_000 ** (1 / len(walk))))) if len(walk) > 1 else 361
    centre, span = (lo + hi) / 2, (hi - lo) / 2
    best = centre
    # the distance changes by at most `lever` [m] per radian of any joint angle (each point is
    # at most that far from any joint centre of its chain)
    chains = [*model.ancestors(a.body)[:-1], *model.ancestors(b.body)[:-1]]
    lever = math.hypot(*a.at) + math.hypot(*b.at)
    lever += sum(math.hypot(*model.parent_joint(body).at) for body in chains)
    for _ in range(40):
        axes = [np.linspace(max(c - w, l), min(c + w, h), n) for c, w, l, h in
                zip(centre, span, lo, hi, strict=True)]
        grid = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
        trig = {j: (np.cos(g), np.sin(g)) for j, g in zip(walk, grid.T, strict=True)}
        d = np.hypot(*(_position(model, a, trig) - _position(model, b, trig)))
        i = int(np.argmin(d))
        best, gap = grid[i], float(d[i])
        step = np.array([(ax[-1] - ax[0]) / (n - 1) if n > 1 else 0.0 for ax in axes])
        if gap < MIN_PIECE_LENGTH / 10 or not np.any(step > 1e-12):
            break
        if gap > MIN_PIECE_LENGTH + lever * float(np.sum(step)):
            break  # no point of the grid's cells can come closer than the threshold
        centre, span, n = best, 2 * step, 11
    return gap, {j: float(v) for j, v in zip(walk, best, strict=True)}


def _position(model: Model, p: Point,
              trig: dict[str, tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Global (2, N) position of body point ``p`` for the joint angles θ whose (cos θ,
    sin θ) ``trig`` gives (others 0), with seed 004's eq. 3 on segments and plain (x, y)
    offsets on the support; each segment's angle φ accumulated as (cos φ, sin φ) by the
    angle-addition formulas (no trigonometric function per segment)."""
    chain = list(reversed(model.ancestors(p.body)))  # support first
    size = len(next(iter(trig.values()))[0]) if trig else 1
    x = np.full(size, float(model.support.position[0]))
    y = np.full(size, float(model.support.position[1]))
    c, s = np.ones(size), np.zeros(size)  # cos φ, sin φ

    def local(at):
        xi, eta = at
        return xi * s + eta * c, -xi * c + eta * s

    for parent, child in zip(chain[:-1], chain[1:], strict=True):
        joint = model.parent_joint(child)
        if parent == model.support.name:
            dx, dy = joint.at
        else:
            dx, dy = local(joint.at)
        x, y = x + dx, y + dy
        if joint.name in trig:
            ct, st = trig[joint.name]
            c, s = c * ct - s * st, s * ct + c * st
    if p.body == model.support.name:
        dx, dy = p.at
    else:
        dx, dy = local(p.at)
    return np.stack([x + dx, y + dy])


def _point_doc(p: Point) -> dict[str, Any]:
    d: dict[str, Any] = {"body": p.body}
    if p.moving is not None:
        d["moving"] = {"joint": p.moving.joint, "xi": p.moving.xi.to_document(),
                       "eta": p.moving.eta.to_document()}
    else:
        d["at"] = [float(p.at[0]), float(p.at[1])]
    if p.z:
        d["z"] = float(p.z)
    if p.active is not None:
        d["active"] = {"joint": p.active.joint, "range": [p.active.lo, p.active.hi]}
    return d


def _parse_path_point(value: Any, key: str, model: Model) -> Point:
    """``{body, at = [ξ, η]}`` with optional ``z`` (out-of-plane position, m), ``active =
    {joint, range = [lo, hi]}`` (a conditional point, angles) and, instead of ``at``,
    ``moving = {joint, xi = F, eta = F}`` (a moving point: F a number or a SimmSpline
    ``{theta, value}`` of the joint's angle)."""
    bodies = list(model.body_names)
    joints = [j.name for j in model.joints]
    t = Table(value, key)
    body = t.string("body")
    if body not in bodies:
        raise t.error("body", f"unknown body '{body}'{did_you_mean(body, bodies)}")

    def joint_of(sub: Table) -> str:
        j = sub.string("joint")
        if j not in joints:
            raise sub.error("joint", f"unknown joint '{j}'{did_you_mean(j, joints)}")
        return j

    moving = None
    if t.has("moving"):
        if t.has("at"):
            raise t.error("at", "a moving point takes 'moving' instead of 'at'")
        mv = t.table("moving")
        moving = PointMotion(joint_of(mv), parse_function(mv.raw("xi"), mv.key("xi")),
                             parse_function(mv.raw("eta"), mv.key("eta")))
        mv.finish()
        at = tuple(float(v) for v in moving.at(0.0))
    else:
        at = t.vector("at", "length")
    z = t.quantity("z", "length", 0.0) if t.has("z") else 0.0
    active = None
    if t.has("active"):
        ac = t.table("active")
        jn = joint_of(ac)
        lo, hi = ac.vector("range", "angle")
        ac.finish()
        if not lo <= hi:
            raise ac.error("range", "expected [lower, upper] with lower <= upper")
        active = ActiveRange(jn, lo, hi)
    t.finish()
    return Point(body=body, at=at, z=z, active=active, moving=moving)
