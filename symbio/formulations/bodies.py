"""Each segment as a free body in its absolute coordinates p = (x_C, y_C, θ) of the lumped
centre of mass (seed 004, eq. 2): M p̈ = f_g + B σ (+ constraint forces), with the
generalized force of a force f at a point r of body i its wrench (eq. 4)::

    [f; (r − r_C) × f]   on the rows of body i

The absolute formulation adds the joint constraints to this; the projective scheme of
the joint coordinates evaluates it on p = g(q) + η(t) and projects it with D (eq. 10).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from symbio.formulations._sympy import sp
from symbio.formulations.base import SupportMotion, distribution, gravity_and_loads, on_angle
from symbio.formulations.parameters import ModelSymbols
from symbio.geometry.algebra import symbolic
from symbio.geometry.frames import BodyFrame, Frames, support_frame
from symbio.model import Model
from symbio.model.paths import PathGeometry

__all__ = ["BodyEquations", "body_coordinate_names", "body_equations", "body_frames"]


def body_coordinate_names(model: Model) -> list[str]:
    """xC_<seg>, yC_<seg>, th_<seg> per segment."""
    return [f"{c}_{s.name}" for s in model.segments for c in ("xC", "yC", "th")]


def body_frames(model: Model, symbols: ModelSymbols, p: Sequence, support: SupportMotion) -> Frames:
    """Frames from p = (x_C, y_C, θ) per segment: origin = r_C − ξ_C u − η_C R u."""
    alg = symbolic()
    bodies = {model.support.name: support_frame(tuple(support.r), alg)}
    for i, seg in enumerate(model.segments):
        _, xi, eta, _ = symbols.lumped_inertia(seg.name)
        xc, yc, th = p[3 * i], p[3 * i + 1], p[3 * i + 2]
        u = alg.axis(th)
        origin = alg.sub((xc, yc), alg.local(u, (xi, eta)))
        bodies[seg.name] = BodyFrame(origin, u, th, alg)
    return Frames(model, bodies, symbols.joint_at, alg)


@dataclass
class BodyEquations:
    """Frames, mass matrix, generalized gravity and muscle matrix in p, and the muscles'
    path geometry."""

    frames: Frames
    M: Any
    f_g: Any
    B: Any
    muscles: list[PathGeometry]


def body_equations(
    model: Model, symbols: ModelSymbols, p: Sequence, support: SupportMotion
) -> BodyEquations:
    """M (diagonal: m, m, J_C per segment), f_g and B of eq. (2) in p."""
    frames = body_frames(model, symbols, p, support)
    alg = frames.alg
    n = len(p)
    M = sp.zeros(n, n)
    for i, seg in enumerate(model.segments):
        m, _, _, J = symbols.lumped_inertia(seg.name)
        M[3 * i, 3 * i] = M[3 * i + 1, 3 * i + 1] = m
        M[3 * i + 2, 3 * i + 2] = J
    index = {seg.name: i for i, seg in enumerate(model.segments)}

    def wrench(body: str, at: Sequence, force: Sequence) -> Any:
        # eq. (4): [f; (r − r_C) × f] on the rows of the body
        out = sp.zeros(n, 1)
        if body not in index:
            return out
        i = index[body]
        rc = (p[3 * i], p[3 * i + 1])
        out[3 * i], out[3 * i + 1] = force[0], force[1]
        out[3 * i + 2] = alg.cross(alg.sub(at, rc), force)
        return out

    f_g = gravity_and_loads(
        model, symbols, n, lambda body, at, force: wrench(body, frames.point(body, at), force),
        frames,
    )
    muscles = [m.path.geometry(model, frames, symbols.muscles[m.name].path) for m in model.muscles]
    B = distribution(model, symbols, muscles, n, wrench, on_angle(frames, p))
    return BodyEquations(frames, M, f_g, B, muscles)
