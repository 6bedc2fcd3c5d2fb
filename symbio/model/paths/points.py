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

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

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
