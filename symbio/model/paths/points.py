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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from symbio.model.errors import ModelError
from symbio.model.paths.base import AppliedForce, Kinematics, Leaf, PathBase, PathGeometry
from symbio.model.reader import Table, parse_point
from symbio.model.types import Model, Point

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
        """The union of the joints spanned by the straight pieces, in model order."""
        crossed: list[str] = []
        for a, b in zip(self.points[:-1], self.points[1:], strict=True):
            for j in model.joints_between(a.body, b.body):
                if j not in crossed:
                    crossed.append(j)
        order = [j.name for j in model.joints]
        return sorted(crossed, key=order.index)

    def body_points(self) -> tuple[Point, ...]:
        return self.points

    def as_path_points(self) -> tuple[Point, ...]:
        return self.points

    # -- model files ---------------------------------------------------------------------
    @classmethod
    def parse(cls, table: Table, model: Model) -> PointsPath:
        """``origin``, optional ``via = [...]`` and ``insertion``, each ``{body, at}``."""
        bodies = list(model.body_names)
        pts = [parse_point(table.raw("origin"), table.key("origin"), bodies)]
        for i, v in enumerate(table.array("via", [])):
            pts.append(parse_point(v, f"{table.key('via')}[{i}]", bodies))
        pts.append(parse_point(table.raw("insertion"), table.key("insertion"), bodies))
        table.finish()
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
        for k, (a, b) in enumerate(zip(pts[:-1], pts[1:], strict=True)):
            gap, where = closest_approach(model, a, b)
            if gap < MIN_PIECE_LENGTH:
                posture = ", ".join(f"{j} = {math.degrees(v):.4g} deg" for j, v in where.items())
                near = "meet" if gap < 1e-9 else f"come within {gap * 1e3:.3g} mm of each other"
                raise ModelError(
                    f"path points {names[k]} (on {a.body}) and {names[k + 1]} (on {b.body}) "
                    f"{near} inside the joints' ranges (at {posture}): there the piece "
                    "between them has no direction, and the muscle's line of action and "
                    "moment arms are undefined; move one of the points or narrow the range",
                    key=table.key(names[k + 1].split("[")[0]),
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
                Point(p.body, (p.at[0] * length_factor(p.body), p.at[1] * length_factor(p.body)))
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
            (
                pt.body,
                leaf(f"{name}_{nm}_xi", f"{key}.path.{kk}.at[0]", pt.at[0], "m", ""),
                leaf(f"{name}_{nm}_eta", f"{key}.path.{kk}.at[1]", pt.at[1], "m", ""),
            )
            for pt, nm, kk in zip(self.points, names, keys, strict=True)
        ]

    def geometry(self, model: Model, kin: Kinematics, c: Any) -> PathGeometry:
        alg = kin.alg
        pts = [(body, kin.point(body, (xi, eta))) for body, xi, eta in c]
        forces: list[AppliedForce] = []
        length: Any = 0
        for (ba, a), (bb, b) in zip(pts[:-1], pts[1:], strict=True):
            delta = alg.sub(b, a)
            L = alg.norm(delta)
            w = alg.scale(1 / L, delta)
            forces.append(AppliedForce(ba, a, w))
            forces.append(AppliedForce(bb, b, alg.scale(-1, w)))
            length = length + L
        arms = {j: _moment_arm(model, kin, pts, j) for j in self.crossed_joints(model)}
        return PathGeometry(forces, length, arms)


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
        theta = dict(zip(walk, grid.T, strict=True))
        d = np.hypot(*(_position(model, a, theta) - _position(model, b, theta)))
        i = int(np.argmin(d))
        best, gap = grid[i], float(d[i])
        step = np.array([(ax[-1] - ax[0]) / (n - 1) if n > 1 else 0.0 for ax in axes])
        if gap < MIN_PIECE_LENGTH / 10 or not np.any(step > 1e-12):
            break
        if gap > MIN_PIECE_LENGTH + lever * float(np.sum(step)):
            break  # no point of the grid's cells can come closer than the threshold
        centre, span, n = best, 2 * step, 11
    return gap, {j: float(v) for j, v in zip(walk, best, strict=True)}


def _position(model: Model, p: Point, theta: dict[str, np.ndarray]) -> np.ndarray:
    """Global (2, N) position of body point ``p`` for joint angles ``theta`` (others 0),
    with seed 004's eq. 3 on segments and plain (x, y) offsets on the support."""
    chain = list(reversed(model.ancestors(p.body)))  # support first
    size = len(next(iter(theta.values()))) if theta else 1
    x = np.full(size, float(model.support.position[0]))
    y = np.full(size, float(model.support.position[1]))
    phi = np.zeros(size)

    def local(at, angle):
        xi, eta = at
        return xi * np.sin(angle) + eta * np.cos(angle), -xi * np.cos(angle) + eta * np.sin(angle)

    for parent, child in zip(chain[:-1], chain[1:], strict=True):
        joint = model.parent_joint(child)
        if parent == model.support.name:
            dx, dy = joint.at
        else:
            dx, dy = local(joint.at, phi)
        x, y = x + dx, y + dy
        phi = phi + theta.get(joint.name, 0.0)
    if p.body == model.support.name:
        dx, dy = p.at
    else:
        dx, dy = local(p.at, phi)
    return np.stack([x + dx, y + dy])


def _moment_arm(model: Model, kin: Kinematics, pts, joint: str) -> Any:
    """−∂l/∂θ_J: each point distal to J moves with ẑ × (P − c_J) per unit θ̇_J."""
    alg = kin.alg
    child = model.joint(joint).child
    centre = kin.joint_centre(joint)

    def velocity(body: str, p: tuple) -> tuple | None:
        return alg.perp(alg.sub(p, centre)) if child in model.ancestors(body) else None

    dl: Any = 0
    for (ba, a), (bb, b) in zip(pts[:-1], pts[1:], strict=True):
        d = alg.sub(b, a)
        u = alg.scale(1 / alg.norm(d), d)
        va, vb = velocity(ba, a), velocity(bb, b)
        if va is None and vb is None:
            continue
        rel = vb if va is None else (alg.scale(-1, va) if vb is None else alg.sub(vb, va))
        dl = dl + alg.dot(u, rel)
    return -dl


def _point_doc(p: Point) -> dict[str, Any]:
    return {"body": p.body, "at": [float(p.at[0]), float(p.at[1])]}
