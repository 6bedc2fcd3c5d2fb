"""Body frames as SymPy expressions of a coordinate set.

Every coordinate set (joint angles, natural coordinates, absolute coordinates) describes
the configuration through the same two quantities per body: the position of its frame
origin (the proximal joint) and the unit vector u of its ξ axis. From those, one
machinery serves all sets: positions of body points (seed 004, eq. 3), relative joint
angles, and the generalized force of a force applied at a point (virtual work).

Sketch (segment i, at absolute angle φᵢ)::

      P ●───────▶ u = ( sin φ, −cos φ)      ξ axis
        │
        ▼ R·u = ( cos φ,  sin φ)            η axis   (R: rotation by +90°)
    point (ξ, η):  r = P + ξ u + η R u
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

#: rotation by +90° (counter-clockwise)
R90 = sp.Matrix([[0, -1], [1, 0]])


def cross2(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    """z-component of the planar cross product a × b."""
    return a[0] * b[1] - a[1] * b[0]


def axis(phi: sp.Expr) -> sp.Matrix:
    """Unit ξ axis of a segment at absolute angle φ: (sin φ, −cos φ)."""
    return sp.Matrix([sp.sin(phi), -sp.cos(phi)])


@dataclass
class BodyFrame:
    """Origin (proximal joint) and unit ξ axis of a body.

    The support has u = (0, −1) (φ = 0, for relative angles) but its points are given
    as global offsets (x, y) from its origin (``global_offsets``), as in model files.
    """

    origin: sp.Matrix
    u: sp.Matrix
    angle: sp.Expr  # absolute angle φ (an expression of the coordinates)
    global_offsets: bool = False

    def point(self, xi: sp.Expr, eta: sp.Expr) -> sp.Matrix:
        """Global position of local point (ξ, η) — seed 004, eq. (3)."""
        if self.global_offsets:
            return self.origin + sp.Matrix([xi, eta])
        return self.origin + xi * self.u + eta * (R90 * self.u)

    def local(self, r: sp.Matrix) -> tuple[sp.Expr, sp.Expr]:
        """Local coordinates (ξ, η) of global point ``r`` in this frame."""
        d = r - self.origin
        if self.global_offsets:
            return d[0], d[1]
        return d.dot(self.u), d.dot(R90 * self.u)


class Frames:
    """Frames of all bodies of a model as expressions of ``coordinates``.

    ``fixed`` lists bodies whose frame does not depend on the coordinates (the support,
    driven): forces on them produce no generalized force.
    """

    def __init__(
        self,
        bodies: dict[str, BodyFrame],
        coordinates: list[sp.Symbol],
        fixed: set[str],
    ) -> None:
        self.bodies = bodies
        self.coordinates = coordinates
        self.fixed = fixed

    def __getitem__(self, body: str) -> BodyFrame:
        return self.bodies[body]

    def point(self, body: str, xi: sp.Expr, eta: sp.Expr) -> sp.Matrix:
        return self.bodies[body].point(xi, eta)

    def relative_angle(self, parent: str, child: str) -> sp.Expr:
        """θ = φ_child − φ_parent."""
        return self.bodies[child].angle - self.bodies[parent].angle

    def generalized_force(self, body: str, at: sp.Matrix, force: sp.Matrix) -> sp.Matrix:
        """Generalized force (a column over ``coordinates``) of ``force`` applied at the
        global point ``at`` of ``body``: Jᵀ f, J the Jacobian of the body-fixed point that
        coincides with ``at`` (its local coordinates held constant)."""
        if body in self.fixed:
            return sp.zeros(len(self.coordinates), 1)
        xi, eta = self.bodies[body].local(at)
        return self.generalized_force_local(body, xi, eta, force)

    def generalized_force_local(
        self, body: str, xi: sp.Expr, eta: sp.Expr, force: sp.Matrix
    ) -> sp.Matrix:
        """Generalized force of ``force`` applied at the local point (ξ, η) of ``body``."""
        n = len(self.coordinates)
        if body in self.fixed:
            return sp.zeros(n, 1)
        fr = self.bodies[body]
        J_o = fr.origin.jacobian(self.coordinates)
        J_u = fr.u.jacobian(self.coordinates)
        J = J_o + xi * J_u + eta * (R90 * J_u)
        return J.T * force
