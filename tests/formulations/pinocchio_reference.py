"""Numeric reference dynamics of a symbio :class:`~symbio.model.Model` with Pinocchio.

An independent implementation (Featherstone's algorithms in Pinocchio) against which the
symbolic equations of motion are tested. Not a test file: tests import it as
``from tests.formulations import pinocchio_reference as ref``.

Mapping (../shared/DESIGN.md; symbio.model.types)
-------------------------------------------------
- Pinocchio tree: ``support_x`` (prismatic X) → ``support_y`` (prismatic Y) → one
  revolute-Z joint per segment, named like the symbio joint, following the tree, added in
  ``model.segments`` order (parents first). The support body is carried by ``support_y``.
  The two prismatic joints are always present; with a fixed support give them zero
  velocity and acceleration. Their configuration is the *absolute* support position
  (x_S, y_S) (placements are identities), so ``q = [x_S, y_S, θ_1, …, θ_n]``.
- Frames: symbio's segment frame has ξ along the segment, which is −Y at φ = 0, and η
  along +X at φ = 0. So a local point (ξ, η) has Pinocchio body coordinates
  (x, y, z) = (η, −ξ, 0), and a rotation by φ about Z reproduces seed 004 eq. (3):
  x = ξ sin φ + η cos φ, y = −ξ cos φ + η sin φ. Support points (and a base joint's
  ``at``) are offsets along the global axes: (x, y, z) = (a, b, 0).
- Each revolute angle is the relative angle θ_J = φ_child − φ_parent.
- Inertia of a segment: its mass, CoM (η_C, −ξ_C, 0) and rotational inertia about the CoM
  diag(J_C/2, J_C/2, J_C) (only the Z entry matters for planar motion); point masses are
  appended to their segment as point inertias.
- Gravity (0, −g, 0) (Pinocchio's default is −Z), or any in-plane vector passed in.
- Loads (constant global forces at body points) enter as RNEA external forces, expressed
  in the local joint frames.

Sign convention of every ``inverse_dynamics_*``: the returned τ is the generalized force
the actuators (muscles) must provide,

    τ = M(q) q̈ + d(q, q̇) − f_g(q) − f_loads(q),

i.e. Pinocchio's ``rnea`` with external forces, so that B σ = τ is the static-optimization
constraint (DESIGN.md: B̄σ = M̄q̈ + d̄ − f̄_g). The support's prescribed translation
enters through the prismatic accelerations; a non-rotating translating base makes the
support velocity irrelevant (it is passed anyway).

Coordinates
-----------
Relative angles θ are ordered like ``model.segments`` (θ_i is the angle of the parent
joint of segment i); absolute angles φ likewise (φ_i of segment i). Arguments are
sequences in that order, or mappings keyed by joint name (θ) or segment name (φ).
θ = A φ with A = :func:`relative_from_absolute` (A_ii = 1, A_i,parent(i) = −1); virtual
work τ_θ·δθ = τ_φ·δφ gives τ_φ = Aᵀ τ_θ and M_φ = Aᵀ M_θ A.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from symbio.model import Model, Point

SUPPORT_X = "support_x"
SUPPORT_Y = "support_y"
N_SUPPORT = 2  # prismatic coordinates ahead of the joint angles in q, v, a


@dataclass(frozen=True)
class PinocchioInfo:
    """How a symbio model maps onto its Pinocchio model.

    ``body_joint``: body name → id of the Pinocchio joint carrying it (the support →
    ``support_y``). ``coordinates``: symbio joint names in coordinate order.
    ``q_index``: symbio joint name → index in q (= index in v). ``support_index``:
    indices of x_S, y_S in q.
    """

    body_joint: dict[str, int]
    coordinates: tuple[str, ...]
    q_index: dict[str, int]
    support_index: tuple[int, int] = (0, 1)


def local_point(model: Model, body: str, at: Sequence[float]) -> np.ndarray:
    """Pinocchio body-frame coordinates (3,) of the local point ``at`` of ``body``."""
    a, b = float(at[0]), float(at[1])
    if body == model.support.name:
        return np.array([a, b, 0.0])
    return np.array([b, -a, 0.0])  # (ξ, η) → (η, −ξ)


def pinocchio_model(model: Model) -> tuple[pin.Model, PinocchioInfo]:
    """A new Pinocchio model of ``model`` and its :class:`PinocchioInfo` (see the module
    docstring for the mapping)."""
    pm = pin.Model()
    pm.name = model.name
    jx = pm.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), SUPPORT_X)
    jy = pm.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), SUPPORT_Y)
    pm.addJointFrame(jx)
    pm.addBodyFrame(model.support.name, jy, pin.SE3.Identity(), pm.addJointFrame(jy))
    body_joint = {model.support.name: jy}
    q_index: dict[str, int] = {}
    coordinates = []
    for seg in model.segments:  # topological order: the parent joint already exists
        j = model.parent_joint(seg.name)
        placement = pin.SE3(np.eye(3), local_point(model, j.parent, j.at))
        jid = pm.addJoint(body_joint[j.parent], pin.JointModelRZ(), placement, j.name)
        xi, eta = seg.com
        rot = np.diag([seg.inertia / 2, seg.inertia / 2, seg.inertia])
        pm.appendBodyToJoint(jid, pin.Inertia(seg.mass, np.array([eta, -xi, 0.0]), rot),
                             pin.SE3.Identity())
        pm.addBodyFrame(seg.name, jid, pin.SE3.Identity(), pm.addJointFrame(jid))
        body_joint[seg.name] = jid
        q_index[j.name] = int(pm.idx_qs[jid])
        coordinates.append(j.name)
    for p in model.point_masses:
        pm.appendBodyToJoint(
            body_joint[p.body],
            pin.Inertia(p.mass, local_point(model, p.body, p.at), np.zeros((3, 3))),
            pin.SE3.Identity(),
        )
    pm.gravity = pin.Motion(np.array([0.0, -model.gravity, 0.0]), np.zeros(3))
    info = PinocchioInfo(body_joint, tuple(coordinates), q_index)
    assert pm.nq == pm.nv == N_SUPPORT + model.dof
    assert [info.q_index[c] for c in coordinates] == list(range(N_SUPPORT, pm.nq))
    return pm, info


@functools.lru_cache(maxsize=64)
def _built(model: Model) -> tuple[pin.Model, PinocchioInfo, pin.Data]:
    pm, info = pinocchio_model(model)
    return pm, info, pm.createData()


# -- coordinates --------------------------------------------------------------------------
def _relative(model: Model, theta) -> np.ndarray:
    if isinstance(theta, Mapping):
        return np.array([float(theta.get(model.parent_joint(s.name).name, 0.0))
                         for s in model.segments])
    out = np.asarray(theta, float).reshape(-1)
    if out.shape != (model.dof,):
        raise ValueError(f"expected {model.dof} relative coordinates, got {out.shape}")
    return out


def _absolute(model: Model, phi) -> np.ndarray:
    if isinstance(phi, Mapping):
        return np.array([float(phi.get(s.name, 0.0)) for s in model.segments])
    out = np.asarray(phi, float).reshape(-1)
    if out.shape != (model.dof,):
        raise ValueError(f"expected {model.dof} absolute coordinates, got {out.shape}")
    return out


def _pair(v, default=(0.0, 0.0)) -> np.ndarray:
    out = np.asarray(default if v is None else v, float).reshape(-1)
    if out.shape != (2,):
        raise ValueError(f"expected a planar vector (x, y), got shape {out.shape}")
    return out


def relative_from_absolute(model: Model) -> np.ndarray:
    """The matrix A (n×n) with θ = A φ: θ_J = φ_child − φ_parent (φ_support = 0)."""
    index = {s.name: i for i, s in enumerate(model.segments)}
    a = np.eye(model.dof)
    for i, s in enumerate(model.segments):
        parent = model.parent_joint(s.name).parent
        if parent != model.support.name:
            a[i, index[parent]] = -1.0
    return a


def configuration(model: Model, theta, support_position=None) -> np.ndarray:
    """Pinocchio configuration q = [x_S, y_S, θ…] (support position defaults to the
    model's nominal ``support.position``)."""
    return np.concatenate([_pair(support_position, model.support.position),
                           _relative(model, theta)])


# -- kinematics ---------------------------------------------------------------------------
def point_position(model: Model, theta, point: Point, support_position=None) -> np.ndarray:
    """Global (x, y) of a body-fixed point, by Pinocchio forward kinematics."""
    pm, info, data = _built(model)
    pin.forwardKinematics(pm, data, configuration(model, theta, support_position))
    return data.oMi[info.body_joint[point.body]].act(local_point(model, point.body,
                                                                 point.at))[:2].copy()


def body_angles(model: Model, theta) -> dict[str, float]:
    """Absolute angle φ of every body, read from Pinocchio's joint placements."""
    pm, info, data = _built(model)
    pin.forwardKinematics(pm, data, configuration(model, theta))
    out = {}
    for body, jid in info.body_joint.items():
        r = data.oMi[jid].rotation
        out[body] = float(np.arctan2(r[1, 0], r[0, 0]))
    return out


# -- dynamics -----------------------------------------------------------------------------
def mass_matrix_relative(model: Model, theta) -> np.ndarray:
    """M_θ (n×n), the mass matrix on the relative angles (pin.crba)."""
    pm, _, data = _built(model)
    m = pin.crba(pm, data, configuration(model, theta))
    m = np.triu(m) + np.triu(m, 1).T  # crba fills the upper triangle
    return m[N_SUPPORT:, N_SUPPORT:].copy()


def mass_matrix_absolute(model: Model, phi) -> np.ndarray:
    """M_φ = Aᵀ M_θ A (n×n), the mass matrix on the absolute angles."""
    a = relative_from_absolute(model)
    return a.T @ mass_matrix_relative(model, a @ _absolute(model, phi)) @ a


def _external_forces(model: Model, pm: pin.Model, info: PinocchioInfo,
                     data: pin.Data) -> pin.StdVec_Force:
    """The model's loads as forces in the local joint frames (after forward kinematics)."""
    fext = pin.StdVec_Force()
    for _ in range(pm.njoints):
        fext.append(pin.Force.Zero())
    for ld in model.loads:
        jid = info.body_joint[ld.body]
        f_local = data.oMi[jid].rotation.T @ np.array([ld.force[0], ld.force[1], 0.0])
        p = local_point(model, ld.body, ld.at)
        fext[jid] = fext[jid] + pin.Force(f_local, np.cross(p, f_local))
    return fext


def inverse_dynamics_relative(
    model: Model,
    theta,
    theta_d,
    theta_dd,
    support_acc=(0.0, 0.0),
    support_vel=(0.0, 0.0),
    support_position=None,
    *,
    gravity=None,
    loads: bool = True,
    include_support: bool = False,
) -> np.ndarray:
    """Generalized forces τ_θ (n,) on the relative angles θ that the actuators must
    provide: τ = M_θ θ̈ + d_θ − f_g − f_loads (see the module docstring).

    ``support_acc`` / ``support_vel`` / ``support_position``: the support's prescribed
    acceleration, velocity and position (x, y); the acceleration acts like a change of
    gravity from g to g − a_S. ``gravity``: an in-plane gravity vector (gx, gy)
    overriding the model's (0, −g). ``loads=False`` leaves the model's loads out.
    ``include_support=True`` returns [F_x, F_y, τ_θ…] (n + 2,), where (F_x, F_y) is
    the force the support must apply to the chain to impose its motion.
    """
    pm, info, data = _built(model)
    q = configuration(model, theta, support_position)
    v = np.concatenate([_pair(support_vel), _relative(model, theta_d)])
    a = np.concatenate([_pair(support_acc), _relative(model, theta_dd)])
    g = _pair(gravity, (0.0, -model.gravity))
    pm.gravity = pin.Motion(np.array([g[0], g[1], 0.0]), np.zeros(3))
    if loads and model.loads:
        pin.forwardKinematics(pm, data, q)
        tau = pin.rnea(pm, data, q, v, a, _external_forces(model, pm, info, data))
    else:
        tau = pin.rnea(pm, data, q, v, a)
    tau = np.array(tau, float)
    return tau if include_support else tau[N_SUPPORT:]


def inverse_dynamics_absolute(
    model: Model,
    phi,
    phi_d,
    phi_dd,
    support_acc=(0.0, 0.0),
    support_vel=(0.0, 0.0),
    support_position=None,
    *,
    gravity=None,
    loads: bool = True,
    include_support: bool = False,
) -> np.ndarray:
    """Generalized forces τ_φ = Aᵀ τ_θ (n,) on the absolute angles φ (same sign
    convention and options as :func:`inverse_dynamics_relative`, with θ = A φ,
    θ̇ = A φ̇, θ̈ = A φ̈)."""
    a = relative_from_absolute(model)
    tau = inverse_dynamics_relative(
        model,
        a @ _absolute(model, phi),
        a @ _absolute(model, phi_d),
        a @ _absolute(model, phi_dd),
        support_acc,
        support_vel,
        support_position,
        gravity=gravity,
        loads=loads,
        include_support=True,
    )
    tau_phi = a.T @ tau[N_SUPPORT:]
    return np.concatenate([tau[:N_SUPPORT], tau_phi]) if include_support else tau_phi
