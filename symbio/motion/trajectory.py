"""A model's motion in every coordinate set: :class:`Trajectory`.

The motion is defined by the absolute angles φ(t) (with φ̇, φ̈) and the support motion
r_S(t) (with ṙ_S, r̈_S); the relative angles θ and the natural coordinates x (with their
derivatives) are derived from them *exactly* (planar kinematics, see
:mod:`symbio.motion.kinematics`), so that problems in joint, relative and natural
coordinates see the same motion.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from symbio.model import Model
from symbio.motion.errors import MotionError
from symbio.motion.kinematics import (
    absolute_from_relative,
    body_motions,
    natural_points,
    point_motion,
    relative_from_absolute,
)
from symbio.motion.smoothing import Smoothing, smooth

CoordinateKind = Literal["joint", "relative", "natural"]


@dataclass
class Trajectory:
    """Motion of a model over K frames (SI units, angles in rad).

    - ``t`` (K,); ``phi``, ``phi_d``, ``phi_dd`` (K, n): absolute angles, one column per
      segment in model order (the paper's joint coordinates q);
    - ``theta``, ``theta_d``, ``theta_dd`` (K, n): relative angles θ_J = φ_child − φ_parent,
      one column per segment's parent joint (``joint_names``);
    - ``r_S``, ``r_S_d``, ``r_S_dd`` (K, 2): support origin motion;
    - ``x``, ``x_d``, ``x_dd`` (K, 2·npoints): natural coordinates (x₁, y₁, x₂, y₂, …) of the
      points ``natural_point_names`` (layout of ``symbio.mechanics.coordinates.natural_layout``).

    Build it with :meth:`from_angles` (or :func:`trajectory_from_angles`), which derives
    θ and x from φ and r_S.
    """

    t: np.ndarray
    phi: np.ndarray
    phi_d: np.ndarray
    phi_dd: np.ndarray
    theta: np.ndarray
    theta_d: np.ndarray
    theta_dd: np.ndarray
    r_S: np.ndarray
    r_S_d: np.ndarray
    r_S_dd: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    x_dd: np.ndarray
    natural_point_names: list[str]
    segment_names: list[str]
    joint_names: list[str]
    synthetic: bool = False
    source: str = ""
    notes: str = ""
    model_name: str = ""
    support_name: str = ""

    def __post_init__(self) -> None:
        K, n, p = self.t.shape[0], len(self.segment_names), len(self.natural_point_names)
        shapes = {
            "phi": (K, n),
            "phi_d": (K, n),
            "phi_dd": (K, n),
            "theta": (K, n),
            "theta_d": (K, n),
            "theta_dd": (K, n),
            "r_S": (K, 2),
            "r_S_d": (K, 2),
            "r_S_dd": (K, 2),
            "x": (K, 2 * p),
            "x_d": (K, 2 * p),
            "x_dd": (K, 2 * p),
        }
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise MotionError(
                    f"Trajectory.{name}: expected shape {shape}, got {getattr(self, name).shape}",
                    file=self.source,
                )

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_angles(
        cls,
        model: Model,
        t: np.ndarray,
        phi: np.ndarray,
        phi_d: np.ndarray,
        phi_dd: np.ndarray,
        r_S: np.ndarray | None = None,
        r_S_d: np.ndarray | None = None,
        r_S_dd: np.ndarray | None = None,
        *,
        synthetic: bool = False,
        source: str = "",
        notes: str = "",
    ) -> Trajectory:
        """The trajectory of absolute angles φ, φ̇, φ̈ (K, n) and support motion (K, 2)
        (None: held at the model's ``support.position``); θ and x follow exactly."""
        t = np.asarray(t, float)
        K, n = t.shape[0], model.dof
        arrays = [np.asarray(a, float) for a in (phi, phi_d, phi_dd)]
        for name, a in zip(("phi", "phi_d", "phi_dd"), arrays, strict=True):
            if a.shape != (K, n):
                raise MotionError(f"{name}: expected shape ({K}, {n}), got {a.shape}", file=source)
        phi, phi_d, phi_dd = arrays
        r_S, r_S_d, r_S_dd = _support(model, K, r_S, r_S_d, r_S_dd, source)
        bodies = body_motions(model, phi, phi_d, phi_dd, r_S, r_S_d, r_S_dd)
        points = natural_points(model)
        cols = [point_motion(bodies[body], at) for _, body, at in points]
        x, x_d, x_dd = (
            np.concatenate([c[i] for c in cols], axis=1) if cols else np.zeros((K, 0))
            for i in range(3)
        )
        return cls(
            t=t,
            phi=phi,
            phi_d=phi_d,
            phi_dd=phi_dd,
            theta=relative_from_absolute(model, phi),
            theta_d=relative_from_absolute(model, phi_d),
            theta_dd=relative_from_absolute(model, phi_dd),
            r_S=r_S,
            r_S_d=r_S_d,
            r_S_dd=r_S_dd,
            x=x,
            x_d=x_d,
            x_dd=x_dd,
            natural_point_names=[p[0] for p in points],
            segment_names=[s.name for s in model.segments],
            joint_names=[model.parent_joint(s.name).name for s in model.segments],
            synthetic=synthetic,
            source=source,
            notes=notes,
            model_name=model.name,
            support_name=model.support.name,
        )

    # -- access ----------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_frames(self) -> int:
        return len(self)

    def coordinates(self, kind: CoordinateKind = "joint") -> tuple[np.ndarray, ...]:
        """(q, q̇, q̈) of a coordinate set: ``"joint"`` (φ), ``"relative"`` (θ) or
        ``"natural"`` (x)."""
        if kind == "joint":
            return self.phi, self.phi_d, self.phi_dd
        if kind == "relative":
            return self.theta, self.theta_d, self.theta_dd
        if kind == "natural":
            return self.x, self.x_d, self.x_dd
        raise ValueError(f"coordinate set must be 'joint', 'relative' or 'natural', got {kind!r}")

    def support_inputs(self) -> np.ndarray:
        """(K, 6) = (x_S, y_S, ẋ_S, ẏ_S, ẍ_S, ÿ_S): the support inputs in the order of
        ``symbio.mechanics.coordinates.SupportMotion.inputs`` (r, ṙ, r̈)."""
        return np.concatenate([self.r_S, self.r_S_d, self.r_S_dd], axis=1)

    def point(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration (each (K, 2)) of the natural point ``name``."""
        try:
            k = self.natural_point_names.index(name)
        except ValueError:
            raise KeyError(f"{name!r}; natural points are {self.natural_point_names}") from None
        sl = slice(2 * k, 2 * k + 2)
        return self.x[:, sl], self.x_d[:, sl], self.x_dd[:, sl]


def _support(model: Model, K: int, r, rd, rdd, source: str):
    given = [a is not None for a in (r, rd, rdd)]
    if not any(given):
        r = np.tile(np.asarray(model.support.position, float), (K, 1))
        return r, np.zeros((K, 2)), np.zeros((K, 2))
    if not all(given):
        raise MotionError(
            "give the support motion r_S with both ṙ_S and r̈_S, or none of them", file=source
        )
    out = []
    for name, a in zip(("r_S", "r_S_d", "r_S_dd"), (r, rd, rdd), strict=True):
        a = np.asarray(a, float)
        if a.shape != (K, 2):
            raise MotionError(f"{name}: expected shape ({K}, 2), got {a.shape}", file=source)
        out.append(a)
    if model.support.motion == "fixed":
        nominal = np.asarray(model.support.position, float)
        if np.max(np.abs(out[0] - nominal)) > 1e-9 or np.max(np.abs(out[1:])) > 1e-9:
            raise MotionError(
                f"support '{model.support.name}' of model '{model.name}' is fixed at "
                f"{tuple(nominal)} but the data move it",
                file=source,
            )
    return tuple(out)


def trajectory_from_angles(
    model: Model,
    t: np.ndarray,
    angles: np.ndarray,
    angles_d: np.ndarray | None = None,
    angles_dd: np.ndarray | None = None,
    *,
    relative: bool = False,
    r_S: np.ndarray | None = None,
    r_S_d: np.ndarray | None = None,
    r_S_dd: np.ndarray | None = None,
    smoothing: Smoothing | None = None,
    synthetic: bool = False,
    source: str = "",
    notes: str = "",
) -> Trajectory:
    """A :class:`Trajectory` from angles (K, n): absolute φ in segment order, or with
    ``relative=True`` θ of each segment's parent joint.

    With ``angles_d`` and ``angles_dd`` (and, if ``r_S`` is given, ``r_S_d`` and
    ``r_S_dd``) the motion is taken as exact. Without derivatives the angles and ``r_S``
    are *samples*: they go through :func:`symbio.motion.smoothing.smooth` (``smoothing``;
    default: cubic splines refit on 4K points, evaluated there), and the trajectory is
    built from the smoothed φ and r_S.
    """
    angles = np.asarray(angles, float)
    if angles.ndim != 2 or angles.shape[1] != model.dof:
        raise MotionError(
            f"angles: expected shape (K, {model.dof}) for model '{model.name}', got {angles.shape}",
            file=source,
        )
    to_phi = (lambda a: absolute_from_relative(model, a)) if relative else (lambda a: a)
    if angles_d is not None and angles_dd is not None:
        return Trajectory.from_angles(
            model,
            t,
            to_phi(angles),
            to_phi(np.asarray(angles_d, float)),
            to_phi(np.asarray(angles_dd, float)),
            r_S,
            r_S_d,
            r_S_dd,
            synthetic=synthetic,
            source=source,
            notes=notes,
        )
    if angles_d is not None or angles_dd is not None:
        raise MotionError(
            "give both angle derivatives or neither (then splines give them)", file=source
        )
    phi = to_phi(angles)
    K = phi.shape[0]
    if r_S_d is not None or r_S_dd is not None:
        raise MotionError("sampled angles take a sampled r_S without derivatives", file=source)
    s = smoothing or Smoothing()
    t_out, q, qd, qdd = smooth(t, phi, s, source=source)
    r, rd, rdd = None, None, None
    if r_S is not None and model.support.motion == "fixed":
        _support(model, K, r_S, np.zeros((K, 2)), np.zeros((K, 2)), source)  # check only
    elif r_S is not None:
        _, r, rd, rdd = smooth(t, r_S, s, source=source)
    how = f"smoothed: {s.describe()}"
    return Trajectory.from_angles(
        model,
        t_out,
        q,
        qd,
        qdd,
        r,
        rd,
        rdd,
        synthetic=synthetic,
        source=source,
        notes="; ".join(p for p in (notes, how) if p),
    )
