"""A model's motion in every coordinate set: :class:`Trajectory`.

The motion is defined by the absolute angles φ(t) (with φ̇, φ̈) and the support motion
r_S(t) (with ṙ_S, r̈_S); the joint angles θ and the positions of any body points (with
their derivatives) follow from them *exactly* (:mod:`symbio.geometry.motion`), so that
every coordinate set sees the same motion.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from symbio.geometry.motion import BodyMotion, body_motions, point_motion
from symbio.geometry.tree import absolute_from_relative, relative_from_absolute
from symbio.model import Model
from symbio.motion.errors import MotionError
from symbio.motion.smoothing import Smoothing, smooth


@dataclass
class Trajectory:
    """Motion of a model over K frames (SI units, angles in rad).

    - ``t`` (K,); ``phi``, ``phi_d``, ``phi_dd`` (K, n): absolute angles, one column per
      segment in model order (the paper's joint coordinates q);
    - ``theta``, ``theta_d``, ``theta_dd`` (K, n): joint angles θ_J = φ_child − φ_parent,
      one column per segment's parent joint (``joint_names``), computed from φ;
    - ``r_S``, ``r_S_d``, ``r_S_dd`` (K, 2): support origin motion;
    - :meth:`points`: positions, velocities and accelerations of any body points, exactly
      (from φ and r_S) — what every coordinate set maps the motion to its own q with
      (:meth:`symbio.formulations.Formulation.coordinates`).

    Build it with :meth:`from_angles` (or :func:`trajectory_from_angles`).
    """

    model: Model
    t: np.ndarray
    phi: np.ndarray
    phi_d: np.ndarray
    phi_dd: np.ndarray
    r_S: np.ndarray
    r_S_d: np.ndarray
    r_S_dd: np.ndarray
    synthetic: bool = False
    source: str = ""
    notes: str = ""
    #: velocities and accelerations given (a file's rate columns, formulas, an analytic
    #: motion), not smoothed: the motion is used at its own frames
    exact: bool = False
    #: (K, 5·loads): each external load's F_x, F_y, P_x, P_y, M_z (global) per frame, in the
    #: model's ``external_loads`` order (:meth:`with_loads`); None without
    loads: np.ndarray | None = field(default=None, repr=False)
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        K, n = self.t.shape[0], self.model.dof
        shapes = {
            "phi": (K, n),
            "phi_d": (K, n),
            "phi_dd": (K, n),
            "r_S": (K, 2),
            "r_S_d": (K, 2),
            "r_S_dd": (K, 2),
        }
        if self.loads is not None:
            shapes["loads"] = (K, 5 * len(self.model.external_loads))
        for name, shape in shapes.items():
            if getattr(self, name).shape != shape:
                raise MotionError(
                    f"Trajectory.{name}: expected shape {shape}, got {getattr(self, name).shape}",
                    file=self.source,
                )
        if self.loads is not None and not np.all(np.isfinite(self.loads)):
            raise MotionError("the external loads are not finite on every frame",
                              file=self.source)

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
        exact: bool = False,
    ) -> Trajectory:
        """The trajectory of absolute angles φ, φ̇, φ̈ (K, n) and support motion (K, 2)
        (None: held at the model's ``support.position``); ``exact``: the derivatives were
        given, not smoothed."""
        t = np.asarray(t, float)
        K, n = t.shape[0], model.dof
        arrays = [np.asarray(a, float) for a in (phi, phi_d, phi_dd)]
        for name, a in zip(("phi", "phi_d", "phi_dd"), arrays, strict=True):
            if a.shape != (K, n):
                raise MotionError(f"{name}: expected shape ({K}, {n}), got {a.shape}", file=source)
        phi, phi_d, phi_dd = arrays
        r_S, r_S_d, r_S_dd = _support(model, K, r_S, r_S_d, r_S_dd, source)
        return cls(
            model=model,
            t=t,
            phi=phi,
            phi_d=phi_d,
            phi_dd=phi_dd,
            r_S=r_S,
            r_S_d=r_S_d,
            r_S_dd=r_S_dd,
            synthetic=synthetic,
            source=source,
            notes=notes,
            exact=exact,
        )

    @classmethod
    def stack(cls, trajectories: Sequence[Trajectory]) -> Trajectory:
        """The frames of several trajectories of one model, one after the other (e.g.
        Monte Carlo samples; the times are concatenated as they are)."""
        first = trajectories[0]
        names = ("t", "phi", "phi_d", "phi_dd", "r_S", "r_S_d", "r_S_dd")
        arrays = {n: np.concatenate([getattr(t, n) for t in trajectories]) for n in names}
        loads = None
        given = [t.loads is not None for t in trajectories]
        if any(given) and not all(given):
            raise MotionError("some of the stacked motions carry external loads and some do "
                              "not", file=first.source)
        if all(given):
            loads = np.concatenate([t.loads for t in trajectories])
        return cls(
            model=first.model,
            **arrays,
            synthetic=any(t.synthetic for t in trajectories),
            source=first.source,
            notes=first.notes,
            exact=all(t.exact for t in trajectories),
            loads=loads,
        )

    def for_model(self, model: Model) -> Trajectory:
        """The same motion (angles and support) of another model with the same segments
        and joints — a variant — whose body points then move with its own geometry."""
        if model is self.model:
            return self
        if self.segment_names != [s.name for s in model.segments] or self.joint_names != [
            model.parent_joint(s.name).name for s in model.segments
        ]:
            raise MotionError(
                f"the motion of model '{self.model.name}' does not fit model '{model.name}' "
                "(other segments or joints)",
                file=self.source,
            )
        if self.loads is not None and [(e.name, e.body) for e in model.external_loads] != [
                (e.name, e.body) for e in self.model.external_loads]:
            raise MotionError(
                f"the external loads of model '{self.model.name}' are not those of model "
                f"'{model.name}'", file=self.source)
        return Trajectory(
            model, self.t, self.phi, self.phi_d, self.phi_dd, self.r_S, self.r_S_d,
            self.r_S_dd, self.synthetic, self.source, self.notes, self.exact, self.loads,
        )

    def frames(self, start: int, stop: int) -> Trajectory:
        """Frames ``start:stop`` as a trajectory of their own (views of these arrays, no
        copy): a long motion solved in chunks (:func:`symbio.solve.solve_chunks`)."""
        cut = slice(start, stop)
        return Trajectory(
            self.model, self.t[cut], self.phi[cut], self.phi_d[cut], self.phi_dd[cut],
            self.r_S[cut], self.r_S_d[cut], self.r_S_dd[cut], self.synthetic, self.source,
            self.notes, self.exact, None if self.loads is None else self.loads[cut],
        )

    def with_loads(self, loads: np.ndarray, notes: str = "") -> Trajectory:
        """This motion with its external loads' values (K, 5 · loads), ``notes`` saying
        where they came from."""
        joined = "; ".join(p for p in (self.notes, notes) if p)
        return replace(self, loads=np.asarray(loads, dtype=float), notes=joined, _cache={})

    # -- access ----------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def n_frames(self) -> int:
        return len(self)

    @property
    def model_name(self) -> str:
        return self.model.name

    @property
    def support_name(self) -> str:
        return self.model.support.name

    @property
    def segment_names(self) -> list[str]:
        return [s.name for s in self.model.segments]

    @property
    def joint_names(self) -> list[str]:
        """The parent joint of each segment, in segment order (the columns of θ)."""
        return [self.model.parent_joint(s.name).name for s in self.model.segments]

    @property
    def theta(self) -> np.ndarray:
        return relative_from_absolute(self.model, self.phi)

    @property
    def theta_d(self) -> np.ndarray:
        return relative_from_absolute(self.model, self.phi_d)

    @property
    def theta_dd(self) -> np.ndarray:
        return relative_from_absolute(self.model, self.phi_dd)

    def body_motions(self) -> dict[str, BodyMotion]:
        """Origin and angle motion of every body (cached)."""
        if "bodies" not in self._cache:
            self._cache["bodies"] = body_motions(
                self.model, self.phi, self.phi_d, self.phi_dd, self.r_S, self.r_S_d, self.r_S_dd
            )
        return self._cache["bodies"]

    def points(
        self, points: Sequence[tuple[str, tuple[float, float]]]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and accelerations (each (K, 2·len(points)), x₁, y₁, x₂, …)
        of the body points ``(body, (ξ, η))``, exactly from φ and r_S."""
        bodies = self.body_motions()
        K = len(self)
        cols = [point_motion(bodies[body], at) for body, at in points]
        return tuple(
            np.concatenate([c[i] for c in cols], axis=1) if cols else np.zeros((K, 0))
            for i in range(3)
        )

    def support_inputs(self) -> np.ndarray:
        """(K, 6 + 5·loads) = (x_S, y_S, ẋ_S, ẏ_S, ẍ_S, ÿ_S) and every external load's
        (F_x, F_y, P_x, P_y, M_z): the known inputs ``s`` of the kernels. A model with
        external loads needs their values (:meth:`with_loads`)."""
        parts = [self.r_S, self.r_S_d, self.r_S_dd]
        if self.model.external_loads:
            if self.loads is None:
                names = ", ".join(e.name for e in self.model.external_loads)
                raise MotionError(
                    f"model '{self.model.name}' has external loads ({names}) whose values "
                    "come with the motion: give them (symbio solve/id --loads FILE)",
                    file=self.source)
            parts.append(self.loads)
        return np.concatenate(parts, axis=1)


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
                f"{tuple(float(v) for v in nominal)} but the data move it",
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
            exact=True,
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
