"""Quantities the studies measure on solutions, the same for every study."""

from __future__ import annotations

import numpy as np

from symbio.kernels import load_kernels
from symbio.model import Model
from symbio.motion import Trajectory
from symbio.optimize import Capacity, capacity
from symbio.solve import MotionSolution, build_problem
from symbio.studies.criteria import threshold

__all__ = [
    "SYNTHETIC_NOTE",
    "active_mask",
    "f_max",
    "infeasible",
    "joint_capacity",
    "moment_arms",
    "reaction_magnitude",
    "similar_role",
]

SYNTHETIC_NOTE = (
    "SYNTHETIC motion: synthetic tasks standing in for the recorded motion of seed 004, "
    "which is not available"
)


def f_max(model: Model, sol: MotionSolution | None = None) -> np.ndarray:
    """Maximal isometric force σ_max·A of each muscle [N]; F₀ of its Hill unit when ``sol``
    is a physiological solve (its ``force_max``)."""
    if sol is not None and sol.activations is not None and sol.force_max is not None:
        return np.asarray(sol.force_max, dtype=float)
    return np.array([m.pcsa * m.stress_max for m in model.muscles])


def active_mask(model: Model, sol: MotionSolution, margin: float | None = None) -> np.ndarray:
    """(K, m) True where a muscle's stress is above σ_min by more than ``margin``·(σ_max −
    σ_min) (default: the ``active`` threshold); in a physiological solve, where its
    activation is above a_min by more than ``margin``·(1 − a_min)."""
    margin = threshold("active") if margin is None else margin
    if sol.activations is not None:
        a_min = np.array([m.physiology.min_activation if m.physiology is not None
                          else m.stress_min / m.stress_max for m in model.muscles])
        return np.nan_to_num(sol.activations, nan=-np.inf) > a_min + margin * (1 - a_min)
    smin = np.array([m.stress_min for m in model.muscles])
    smax = np.array([m.stress_max for m in model.muscles])
    return np.nan_to_num(sol.sigma, nan=-np.inf) > smin + margin * (smax - smin)


def reaction_magnitude(sol: MotionSolution, joint: str) -> np.ndarray:
    """|R| of a joint per frame [N] (NaN on frames without a solution)."""
    r = sol.reactions[joint]
    return np.hypot(r[:, 0], r[:, 1])


def infeasible(sol: MotionSolution) -> int:
    """Number of frames whose status is not 'optimal'."""
    return int(np.sum(sol.status != "optimal"))


def busiest_joint(model: Model) -> str:
    """The joint crossed by the most muscles (ties: the later joint in model order)."""
    counts = {j.name: 0 for j in model.joints}
    for m in model.muscles:
        for j in model.crossed_joints(m):
            counts[j] += 1
    return max(reversed(list(counts)), key=lambda j: counts[j])


def joint_capacity(model: Model, traj: Trajectory) -> Capacity:
    """Per frame and joint, the torque the motion demands (the joint-angle inverse dynamics)
    and the largest flexor and extensor torque the muscles give within their bounds
    (:func:`symbio.optimize.capacity`), from the model's joint-angle kernels."""
    kernels = load_kernels(model, "joint_angles")
    problem = build_problem(model, traj.for_model(model), "joint_angles", kernels)
    return capacity(problem, traj.for_model(model).joint_names)


def moment_arms(model: Model, traj: Trajectory) -> np.ndarray:
    """(K, joints, muscles) signed moment arms (+ flexor) over the motion, from the kernels."""
    kernels = load_kernels(model, "joint_angles")
    t = traj.for_model(model)
    return kernels.joint_angles_moment_arms(t.theta, t.support_inputs())


def actions(model: Model, arms: np.ndarray) -> dict[str, dict[str, str]]:
    """Per muscle, its action at each joint it crosses over the motion: ``flexor`` (moment
    arm > 0 on every frame), ``extensor`` (< 0 on every frame) or ``mixed``; ``arms`` as
    :func:`moment_arms` gives them."""
    joints = [j.name for j in model.joints]
    out: dict[str, dict[str, str]] = {}
    for i, m in enumerate(model.muscles):
        acts = {}
        for j in model.crossed_joints(m):
            r = arms[:, joints.index(j), i]
            acts[j] = "flexor" if np.all(r > 0) else "extensor" if np.all(r < 0) else "mixed"
        out[m.name] = acts
    return out


def similar_role(model: Model, muscle: str, arms: np.ndarray) -> list[str]:
    """The muscles with a role similar to ``muscle``'s: each crosses only joints that
    ``muscle`` crosses, and has ``muscle``'s action at every one of them (flexor or
    extensor over the whole motion; ``arms`` from :func:`moment_arms`)."""
    acts = actions(model, arms)
    own = acts[muscle]
    return [
        name
        for name, a in acts.items()
        if name != muscle
        and a
        and all(j in own and own[j] == act and act != "mixed" for j, act in a.items())
    ]

