"""Inverse dynamics of a motion: the generalized forces behind ``symbio id`` (issue 16).

The joint torques τ = M q̈ + d − f_g in joint (relative) angles — what the muscles (and
any reserves) must provide about each joint — from the ``joint_angles`` kernels, for every
frame of a motion. Written as OpenSim's InverseDynamicsTool writes them: one column per
coordinate, ``<coordinate>_moment`` [N m], named as the motion files name the joint's angle
(its first ``coordinates`` name in the model file, else the joint's name) and in that
coordinate's sign (θ = sign · θ_file + offset, so τ_file = sign · τ).

>>> from symbio.model import load_model
>>> res = inverse_dynamics(load_model("upper_limb"), "synthetic")
>>> list(res.columns())[:2], res.tau.shape
(['S_moment', 'E_moment'], (360, 2))
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbio.atomic import replacing_file, write_text
from symbio.formulations import formulation
from symbio.kernels import kernel_package
from symbio.model import Model, content_hash
from symbio.motion import Trajectory, load_motion
from symbio.motion.formats.sto import write_sto
from symbio.tabular import write_rows

__all__ = ["InverseDynamics", "inverse_dynamics"]

#: the coordinate set whose generalized forces are the joint torques
JOINT_SET = "joint_angles"


@dataclass(frozen=True)
class InverseDynamics:
    """Joint torques of every frame: ``tau`` (K, n) [N m] about ``joints`` (model order),
    in the sign of each joint's file coordinate ``names``; ``time`` (K,) [s]."""

    model: str
    time: np.ndarray = field(repr=False)
    joints: tuple[str, ...]
    names: tuple[str, ...]
    tau: np.ndarray = field(repr=False)
    #: a floating base's generalized forces: the force (K, 2) [N] the support exerts on
    #: the bodies (OpenSim's residual forces of the base's translations), named after the
    #: support's motion columns; None when the support has no coordinates
    base_force: np.ndarray | None = field(default=None, repr=False)
    base_names: tuple[str, str] | None = None
    synthetic: bool = False
    notes: str = field(default="", repr=False)
    model_hash: str = field(default="", repr=False)
    #: the joints whose parent is the support (their moments come first)
    joints_on_support: tuple[str, ...] = ()

    def columns(self) -> dict[str, np.ndarray]:
        """``<coordinate>_moment`` → (K,) [N m] and, for a floating base, ``<tx>_force``,
        ``<ty>_force`` [N] after the moments of the joints on the support, as OpenSim names
        and orders them."""
        cols: dict[str, np.ndarray] = {}
        on_base = sum(1 for j in self.joints_on_support)
        for i, n in enumerate(self.names):
            cols[f"{n}_moment"] = self.tau[:, i]
            if self.base_force is not None and i == on_base - 1:
                for k, c in enumerate(self.base_names or ()):
                    cols[f"{c}_force"] = self.base_force[:, k]
        return cols

    def to_sto(self, path: str | Path) -> Path:
        """OpenSim storage (``inverse_dynamics`` .sto), written to a temporary sibling and
        renamed into place."""
        return write_sto(path, self.time, self.columns(), name="inverse_dynamics",
                         linear=tuple(self.columns()), notes=self.notes,
                         synthetic=self.synthetic, source=self.model)

    def to_csv(self, path: str | Path) -> Path:
        """Plain CSV (``time`` and the columns, SI) and a JSON sidecar ``<path>.json`` with
        the model, its content hash and each column's unit; returns the sidecar's path."""
        path = Path(path)
        cols = self.columns()
        with replacing_file(path, "wb") as f:
            f.write(("time," + ",".join(cols) + "\n").encode())
            write_rows(f, [self.time, *cols.values()], ",", missing="")
        meta = {
            "written_by": "symbio id", "model": self.model, "model_hash": self.model_hash,
            "synthetic": self.synthetic,
            "notes": [ln for ln in self.notes.splitlines() if ln],
            "columns": {"time": {"unit": "s"}, **{
                f"{n}_moment": {"unit": "N m", "meaning": f"generalized force of joint {j}'s "
                                                         f"coordinate {n}: M q'' + d - f_g"}
                for j, n in zip(self.joints, self.names, strict=True)}, **{
                f"{c}_force": {"unit": "N", "meaning": f"force along {'xy'[k]} the support "
                                                      "exerts on the bodies (the floating "
                                                      "base's residual)"}
                for k, c in enumerate(self.base_names or ())}},
        }
        sidecar = Path(str(path) + ".json")
        write_text(sidecar, json.dumps(meta, indent=2, ensure_ascii=False) + "\n")
        return sidecar


def inverse_dynamics(
    model: Model, motion: str | Path | Trajectory = "synthetic", *,
    kernels_dir: str | Path | None = None, backend: str = "auto", **motion_options,
) -> InverseDynamics:
    """The joint torques of ``motion`` (a file, ``"synthetic"`` or a
    :class:`~symbio.motion.Trajectory`) from the model's ``joint_angles`` kernels (compiled
    or found as :func:`symbio.solve.solve_motion` does)."""
    traj = (motion.for_model(model) if isinstance(motion, Trajectory)
            else load_motion(model, motion, **motion_options))
    fm = formulation(JOINT_SET, model)
    kernels = kernel_package(model, (fm.name,), kernels_dir=kernels_dir).load(backend)
    q, qd, qdd = fm.coordinates(traj)
    tau = fm.kernel(kernels, "inverse_dynamics")(q, qd, qdd, traj.support_inputs())[:, :, 0]
    joints = tuple(model.parent_joint(s.name).name for s in model.segments)
    names, signs = [], []
    for j in joints:
        coords = model.joint(j).coordinates
        names.append(coords[0].name if coords else j)
        signs.append(coords[0].sign if coords else 1.0)
    # the joints on the support first (OpenSim's order: the base's coordinates lead)
    sup = model.support.name
    order = sorted(range(len(joints)), key=lambda i: model.joint(joints[i]).parent != sup)
    on_support = tuple(joints[i] for i in order if model.joint(joints[i]).parent == sup)
    base_force = None
    if model.support.motion == "prescribed" and model.support.coordinates:
        sigma = np.zeros((len(traj.t), len(model.muscles)))
        R = fm.reactions(kernels, traj, sigma)
        base_force = sum(R[j] for j in on_support)
    return InverseDynamics(
        model=model.name, time=np.asarray(traj.t, float),
        joints=tuple(joints[i] for i in order), names=tuple(names[i] for i in order),
        tau=(tau * np.asarray(signs))[:, order], synthetic=bool(traj.synthetic),
        notes=getattr(traj, "notes", "") or "", model_hash=content_hash(model),
        base_force=base_force,
        base_names=model.support.coordinates if base_force is not None else None,
        joints_on_support=on_support,
    )
