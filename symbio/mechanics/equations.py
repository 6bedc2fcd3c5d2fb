"""Closed-form equations of motion of a model in joint, relative, natural or absolute
coordinates — one derivation, several coordinate sets (seed 004, §3).

>>> from symbio.model import load_model
>>> eq = derive(load_model("upper_limb"), "joint")
>>> eq.mass_matrix.shape, eq.B.shape
((2, 2), (2, 8))

The three forms:

- joint / relative (eq. 10):   M̄ q̈ + d̄ = f̄_g + B̄ σ,  with M̄ = DᵀMD, d̄ = DᵀMγ,
  f̄_g = Dᵀf_g, B̄ = DᵀB, and the reactions λ* = E*ᵀ[f_g + Bσ − M(Dq̈ + γ)] (eq. 11);
- natural (eq. 13/19):          M̂ ẍ = f̂_g + B̂ σ − Ĉᵀ λ̂,  Φ̂(x, t) = 0;
- absolute (eq. 2):             M p̈ = f_g + B σ − Cᵀ λ,  Φ(p, t) = 0.

For the DAE forms, ``constraint_rhs`` is the right-hand side of the acceleration
constraint C q̈ = rhs (from Φ̈ = 0). ``gravity`` includes constant external loads.
Nothing is inverted or solved symbolically (DESIGN.md, "Expression swell").
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import sympy as sp

from symbio.mechanics.coordinates import (
    COORDINATE_SETS,
    NaturalLayout,
    SupportMotion,
    absolute_frames,
    angle_frames,
    coordinate_symbols,
    lumped_inertia,
    natural_frames,
    natural_layout,
)
from symbio.mechanics.frames import R90, Frames, cross2
from symbio.mechanics.muscles import MuscleGeometry, all_muscles
from symbio.mechanics.parameters import ModelSymbols
from symbio.model import Model


@dataclass
class Equations:
    """SymPy equations of one model in one coordinate set.

    Attributes are SymPy matrices in the coordinates ``q``, velocities ``qd``,
    accelerations ``qdd``, support inputs ``support`` (r_S, ṙ_S, r̈_S when prescribed),
    muscle stresses ``sigma`` and the model parameters ``symbols.parameters``.
    """

    model: Model
    coords: str
    symbols: ModelSymbols
    q: list[sp.Symbol]
    qd: list[sp.Symbol]
    qdd: list[sp.Symbol]
    coordinate_names: list[str]
    support: SupportMotion
    sigma: list[sp.Symbol]
    mass_matrix: sp.Matrix
    velocity_terms: sp.Matrix
    gravity: sp.Matrix
    B: sp.Matrix
    frames: Frames
    muscles: list[MuscleGeometry]
    constraints: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))
    constraint_jacobian: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))
    constraint_rhs: sp.Matrix = field(default_factory=lambda: sp.zeros(0, 1))
    constraint_names: list[str] = field(default_factory=list)
    #: joint coordinates only: D = ∂g/∂q, γ = Ḋq̇ + η̈, E* and λ* (eqs. 9, 11)
    D: sp.Matrix | None = None
    gamma: sp.Matrix | None = None
    E_star: sp.Matrix | None = None
    lambda_star: sp.Matrix | None = None
    #: joint coordinates only: B̄ = DᵀB computed as in eq. (10) (``B`` is the same matrix
    #: from the moment arms, cheaper to evaluate)
    B_projected: sp.Matrix | None = None
    reaction_joints: list[str] = field(default_factory=list)
    #: natural coordinates only
    layout: NaturalLayout | None = None
    #: force on each segment from its parent at its proximal joint (global frame), as
    #: an expression of q, q̇, q̈, σ and (DAE forms) the multipliers ``multipliers``
    reactions: dict[str, sp.Matrix] = field(default_factory=dict)
    multipliers: list[sp.Symbol] = field(default_factory=list)
    derivation_seconds: float = 0.0

    @property
    def n(self) -> int:
        return len(self.q)

    def inverse_dynamics(self) -> sp.Matrix:
        """Joint coordinates: the generalized forces needed, M̄q̈ + d̄ − f̄_g."""
        return self.mass_matrix * sp.Matrix(self.qdd) + self.velocity_terms - self.gravity

    def muscle_lengths(self) -> sp.Matrix:
        return sp.Matrix([g.length for g in self.muscles])

    def muscle_velocities(self) -> sp.Matrix:
        """Shortening velocities v = −dl/dt = −(∂l/∂q) q̇ (seed 004, eq. 24)."""
        L = self.muscle_lengths()
        return -(L.jacobian(self.q) * sp.Matrix(self.qd))

    def matrices(self) -> dict[str, sp.Matrix]:
        """The named matrices of this form, for printing and emission."""
        out = {
            "mass_matrix": self.mass_matrix,
            "velocity_terms": self.velocity_terms,
            "gravity": self.gravity,
            "B": self.B,
        }
        if self.constraints.shape[0]:
            out["constraints"] = self.constraints
            out["constraint_jacobian"] = self.constraint_jacobian
            out["constraint_rhs"] = self.constraint_rhs
        if self.D is not None:
            out["D"] = self.D
            out["gamma"] = self.gamma
            out["E_star"] = self.E_star
        return out


def _time_derivative(expr: sp.Matrix, q: list, qd: list, support: SupportMotion) -> sp.Matrix:
    """d/dt of an expression of q and r_S (chain rule; no explicit time)."""
    out = expr.jacobian(q) * sp.Matrix(qd)
    if support.inputs:
        out += expr.jacobian(list(support.r)) * support.rd
    return out


def _gravity_and_loads(model: Model, symbols: ModelSymbols, frames: Frames) -> sp.Matrix:
    """Generalized gravity (at each lumped centre of mass) and external loads."""
    f = sp.zeros(len(frames.coordinates), 1)
    for seg in model.segments:
        m, xi, eta, _ = lumped_inertia(symbols, seg.name)
        f += frames.generalized_force_local(seg.name, xi, eta, sp.Matrix([0, -m * symbols.g]))
    for body, xi, eta, fx, fy in symbols.loads:
        f += frames.generalized_force_local(body, xi, eta, sp.Matrix([fx, fy]))
    return f


def _distribution(model: Model, symbols: ModelSymbols, frames: Frames, muscles) -> sp.Matrix:
    """B: column j is the generalized force of muscle j per unit stress (F = A σ)."""
    cols = []
    for mus, geo in zip(model.muscles, muscles, strict=True):
        col = sp.zeros(len(frames.coordinates), 1)
        for f in geo.forces:
            col += frames.generalized_force(f.body, f.at, f.force)
        cols.append(symbols.muscles[mus.name].A * col)
    return sp.Matrix.hstack(*cols) if cols else sp.zeros(len(frames.coordinates), 0)


def _velocity_symbols(names: list[str]) -> tuple[list[sp.Symbol], list[sp.Symbol]]:
    qd = [sp.Symbol(f"{n}_d", real=True) for n in names]
    qdd = [sp.Symbol(f"{n}_dd", real=True) for n in names]
    return qd, qdd


def _sigma(model: Model) -> list[sp.Symbol]:
    return [sp.Symbol(f"sigma_{m.name}", real=True) for m in model.muscles]


# ---------------------------------------------------------------------------------------
# absolute coordinates p (eq. 2)
# ---------------------------------------------------------------------------------------
def _absolute_core(model: Model, symbols: ModelSymbols, p, support: SupportMotion):
    """M, f_g, B of eq. (2) in p, and the p-frames."""
    frames = absolute_frames(model, symbols, p, support)
    n = len(p)
    M = sp.zeros(n, n)
    for i, seg in enumerate(model.segments):
        m, _, _, J = lumped_inertia(symbols, seg.name)
        M[3 * i, 3 * i] = M[3 * i + 1, 3 * i + 1] = m
        M[3 * i + 2, 3 * i + 2] = J
    index = {seg.name: i for i, seg in enumerate(model.segments)}

    def wrench(body: str, at: sp.Matrix, force: sp.Matrix) -> sp.Matrix:
        # eq. (4): [f; (r − r_C) × f] on the rows of the body
        out = sp.zeros(n, 1)
        if body not in index:
            return out
        i = index[body]
        rc = sp.Matrix([p[3 * i], p[3 * i + 1]])
        out[3 * i], out[3 * i + 1] = force[0], force[1]
        out[3 * i + 2] = cross2(at - rc, force)
        return out

    frames.generalized_force = wrench  # type: ignore[method-assign]
    frames.generalized_force_local = (  # type: ignore[method-assign]
        lambda body, xi, eta, force: wrench(body, frames.point(body, xi, eta), force)
    )
    fg = _gravity_and_loads(model, symbols, frames)
    muscles = all_muscles(model, symbols, frames)
    B = _distribution(model, symbols, frames, muscles)
    return frames, M, fg, B, muscles


def _joint_constraints(model: Model, symbols: ModelSymbols, frames: Frames, support):
    """Φ_J = r_J(from parent) − r_J(from child) = 0, two per joint; its multiplier is
    then the force on the child from the parent."""
    rows, names = [], []
    for j in model.joints:
        from_parent = frames.point(j.parent, *symbols.joint_at[j.name])
        from_child = frames[j.child].origin
        d = from_parent - from_child
        rows += [d[0], d[1]]
        names += [f"{j.name}_x", f"{j.name}_y"]
    return sp.Matrix(rows), names


def _dae_rhs(Phi: sp.Matrix, C: sp.Matrix, x, xd, support: SupportMotion) -> sp.Matrix:
    """Φ̈ = C ẍ + Ċẋ + Φ_tt = 0  ⇒  C ẍ = −Ċẋ − (∂Φ/∂r_S) r̈_S (Φ is linear in r_S)."""
    Cd_xd = _time_derivative(C * sp.Matrix(xd), x, xd, support)
    rhs = -Cd_xd
    if support.inputs:
        dPhi_dr = Phi.jacobian(list(support.r))
        rhs -= dPhi_dr * support.rdd
        # mixed terms from the r_S dependence of C vanish because Φ is linear in r_S
    return rhs


def derive_absolute(model: Model, symbols: ModelSymbols | None = None) -> Equations:
    """Absolute coordinates p = (x_C, y_C, θ) per segment: eq. (2) with its constraints."""
    t0 = time.perf_counter()
    symbols = symbols or ModelSymbols(model)
    support = SupportMotion.of(symbols)
    p, names = coordinate_symbols(model, "absolute")
    pd, pdd = _velocity_symbols(names)
    frames, M, fg, B, muscles = _absolute_core(model, symbols, p, support)
    Phi, cnames = _joint_constraints(model, symbols, frames, support)
    C = Phi.jacobian(p)
    rhs = _dae_rhs(Phi, C, p, pd, support)
    lam = [sp.Symbol(f"lambda_{c}", real=True) for c in cnames]
    reactions = {j.child: sp.Matrix(lam[2 * k : 2 * k + 2]) for k, j in enumerate(model.joints)}
    return Equations(
        model=model,
        coords="absolute",
        symbols=symbols,
        q=p,
        qd=pd,
        qdd=pdd,
        coordinate_names=names,
        support=support,
        sigma=_sigma(model),
        mass_matrix=M,
        velocity_terms=sp.zeros(len(p), 1),
        gravity=fg,
        B=B,
        frames=frames,
        muscles=muscles,
        constraints=Phi,
        constraint_jacobian=C,
        constraint_rhs=rhs,
        constraint_names=cnames,
        reactions=reactions,
        multipliers=lam,
        derivation_seconds=time.perf_counter() - t0,
    )


# ---------------------------------------------------------------------------------------
# joint coordinates: absolute or relative angles (eqs. 7–12)
# ---------------------------------------------------------------------------------------
def derive_joint(
    model: Model,
    kind: str = "joint",
    symbols: ModelSymbols | None = None,
    reaction_joints: list[str] | None = None,
) -> Equations:
    """Joint coordinates by the projective scheme of seed 004 §3.1: from p = g(q) + η(t)
    (eq. 8), D = ∂g/∂q (eq. 9/12), γ = Ḋq̇ + η̈, then eq. (10); the augmented coordinates
    z* open the joints in ``reaction_joints`` (default: all) for E* and λ* (eqs. 9, 11).

    ``kind = "joint"``: q = absolute angles φ (the paper's); ``"relative"``: q = θ.
    """
    t0 = time.perf_counter()
    symbols = symbols or ModelSymbols(model)
    support = SupportMotion.of(symbols)
    q, names = coordinate_symbols(model, kind)
    qd, qdd = _velocity_symbols(names)
    frames, phi = angle_frames(model, symbols, q, kind, support)

    # p = g(q) + η(t): the lumped centres of mass and angles (eq. 8)
    p_rows = []
    for seg in model.segments:
        _, xi, eta, _ = lumped_inertia(symbols, seg.name)
        rc = frames.point(seg.name, xi, eta)
        p_rows += [rc[0], rc[1], phi[seg.name]]
    p_of_q = sp.Matrix(p_rows)
    D = p_of_q.jacobian(q)  # eq. (9)
    Dqd = D * sp.Matrix(qd)
    gamma = Dqd.jacobian(q) * sp.Matrix(qd)  # Ḋq̇
    if support.inputs:  # + η̈: the support acceleration on every x_C, y_C row
        eta_dd = []
        for _ in model.segments:
            eta_dd += [support.rdd[0], support.rdd[1], 0]
        gamma += sp.Matrix(eta_dd)

    # M, f_g, B of the absolute formulation, evaluated on p = g(q) + η(t)
    p_sym, _ = coordinate_symbols(model, "absolute")
    _, M, fg_p, B_p, _ = _absolute_core(model, symbols, p_sym, support)
    on_q = dict(zip(p_sym, p_rows, strict=True))
    fg_p = fg_p.xreplace(on_q)
    B_p = B_p.xreplace(on_q)
    M = M.xreplace(on_q)

    Mbar = D.T * M * D
    dbar = D.T * M * gamma
    fgbar = D.T * fg_p
    B_projected = D.T * B_p  # eq. (10): B̄ = DᵀB

    # muscle geometry directly in q (lengths, moment arms, velocities)
    muscles = all_muscles(model, symbols, frames)
    # The same B̄ from the moment arms (invariant 1: the generalized force of a muscle on
    # the relative angle of joint J is r_J·F), far cheaper to evaluate than DᵀB; the
    # tests check B̄ == DᵀB (invariant 3). In absolute angles, θ = Tφ ⇒ B̄_φ = Tᵀ B̄_θ.
    Bbar = _moment_arm_distribution(model, symbols, muscles, kind)

    # augmented coordinates z*: opening joint J translates its child's whole subtree
    reaction_joints = (
        list(reaction_joints) if reaction_joints is not None else [j.name for j in model.joints]
    )
    cols = []
    for jn in reaction_joints:
        child = model.joint(jn).child
        for axis_ in (0, 1):
            col = []
            for seg in model.segments:
                moved = child in model.ancestors(seg.name)
                col += [int(moved and axis_ == 0), int(moved and axis_ == 1), 0]
            cols.append(sp.Matrix(col))
    E_star = sp.Matrix.hstack(*cols) if cols else sp.zeros(len(p_rows), 0)
    sigma = _sigma(model)
    pdd = D * sp.Matrix(qdd) + gamma
    lambda_star = E_star.T * (fg_p + B_p * sp.Matrix(sigma) - M * pdd)  # eq. (11)
    # λ* is the generalized force along z* of everything but the joint: minus the force
    # the parent exerts on the child subtree.
    reactions = {
        model.joint(jn).child: -lambda_star[2 * k : 2 * k + 2, 0]
        for k, jn in enumerate(reaction_joints)
    }
    return Equations(
        model=model,
        coords=kind,
        symbols=symbols,
        q=q,
        qd=qd,
        qdd=qdd,
        coordinate_names=names,
        support=support,
        sigma=sigma,
        mass_matrix=Mbar,
        velocity_terms=dbar,
        gravity=fgbar,
        B=Bbar,
        frames=frames,
        muscles=muscles,
        D=D,
        gamma=gamma,
        E_star=E_star,
        lambda_star=lambda_star,
        B_projected=B_projected,
        reaction_joints=reaction_joints,
        reactions=reactions,
        derivation_seconds=time.perf_counter() - t0,
    )


def _moment_arm_distribution(model: Model, symbols: ModelSymbols, muscles, kind: str):
    """B̄ with column j = A_j × (signed moment arms of muscle j about each segment's
    parent joint); for absolute angles, pre-multiplied by Tᵀ (θ = Tφ)."""
    names = [s.name for s in model.segments]
    n, m = len(names), len(model.muscles)
    B_rel = sp.zeros(n, m)
    for i, seg in enumerate(model.segments):
        joint = model.parent_joint(seg.name).name
        for j, (mus, geo) in enumerate(zip(model.muscles, muscles, strict=True)):
            if joint in geo.moment_arms:
                B_rel[i, j] = symbols.muscles[mus.name].A * geo.moment_arms[joint]
    if kind == "relative":
        return B_rel
    T = sp.zeros(n, n)
    for i, seg in enumerate(model.segments):
        T[i, i] = 1
        parent = model.parent_joint(seg.name).parent
        if parent in names:
            T[i, names.index(parent)] = -1
    return T.T * B_rel


# ---------------------------------------------------------------------------------------
# natural coordinates (eqs. 13–19)
# ---------------------------------------------------------------------------------------
def natural_mass_block(m, xi, eta, J, l) -> sp.Matrix:
    """4×4 mass matrix of a segment in its basic points (P, Q) — seed 004 eq. (15).

    From T = ½ m |ṙ_C|² + ½ J_C θ̇² with r_C = P + C_c (Q − P), C_c = (ξ/l) I + (η/l) R and
    θ̇² = |Q̇ − Ṗ|²/l²: M̂ᵢ = m [I − C_c, C_c]ᵀ[I − C_c, C_c] + (J_C/l²)[−I, I]ᵀ[−I, I],
    which is eq. (15) with μ = mξ/l, ν = mη/l and j = (J_C + m(ξ² + η²))/l², the inertia
    about the proximal point over l².
    """
    I2 = sp.eye(2)
    Cc = (xi / l) * I2 + (eta / l) * R90
    G = sp.Matrix.hstack(I2 - Cc, Cc)
    H = sp.Matrix.hstack(-I2, I2)
    return m * (G.T * G) + (J / l**2) * (H.T * H)


def derive_natural(model: Model, symbols: ModelSymbols | None = None) -> Equations:
    """Natural coordinates: basic points at the joints and distal ends (seed 004 §3.2)."""
    t0 = time.perf_counter()
    symbols = symbols or ModelSymbols(model)
    support = SupportMotion.of(symbols)
    layout = natural_layout(model, symbols)
    names = [f"{c}_{p}" for p in layout.point_names for c in ("x", "y")]
    x = [sp.Symbol(n, real=True) for n in names]
    xd, xdd = _velocity_symbols(names)
    frames = natural_frames(model, symbols, x, layout, support)
    n = len(x)

    def seg_index(seg: str) -> list[int]:
        a, b = layout.P[seg], layout.Q[seg]
        return [2 * a, 2 * a + 1, 2 * b, 2 * b + 1]

    M = sp.zeros(n, n)
    for seg in model.segments:
        m, xi, eta, J = lumped_inertia(symbols, seg.name)
        block = natural_mass_block(m, xi, eta, J, symbols.segments[seg.name].l)
        idx = seg_index(seg.name)
        for a in range(4):
            for b in range(4):
                M[idx[a], idx[b]] += block[a, b]
    fg = _gravity_and_loads(model, symbols, frames)
    muscles = all_muscles(model, symbols, frames)
    B = _distribution(model, symbols, frames, muscles)

    # constraints (eq. 14): constant distances first, then the joints' ties and drivers
    rows, cnames = [], []
    for seg in model.segments:
        fr = frames[seg.name]
        qv = sp.Matrix([x[2 * layout.Q[seg.name]], x[2 * layout.Q[seg.name] + 1]])
        d = qv - fr.origin
        rows.append(d.dot(d) - symbols.segments[seg.name].l ** 2)
        cnames.append(f"length_{seg.name}")
    for jn in layout.tied:
        j = model.joint(jn)
        child_p = frames[j.child].origin
        on_parent = frames.point(j.parent, *symbols.joint_at[jn])
        d = child_p - on_parent
        rows += [d[0], d[1]]
        cnames += [f"{jn}_x", f"{jn}_y"]
    Phi = sp.Matrix(rows)
    C = Phi.jacobian(x)
    rhs = _dae_rhs(Phi, C, x, xd, support)
    lam = [sp.Symbol(f"lambda_{c}", real=True) for c in cnames]

    # reactions: the force on each segment from its parent at P, from the segment's own
    # equations M̂ᵢẍᵢ = f̂ᵢ + B̂ᵢσ − Ĉᵢᵀλ̂ᵢ + [R; 0]  (its own distance constraint only)
    sigma = _sigma(model)
    reactions = {}
    for k, seg in enumerate(model.segments):
        idx = seg_index(seg.name)
        own = [x[i] for i in idx]
        sub = Frames(frames.bodies, own, frames.fixed)
        m, xi, eta, J = lumped_inertia(symbols, seg.name)
        f_own = sub.generalized_force_local(seg.name, xi, eta, sp.Matrix([0, -m * symbols.g]))
        for body, lxi, leta, fx, fy in symbols.loads:
            if body == seg.name:
                f_own += sub.generalized_force_local(body, lxi, leta, sp.Matrix([fx, fy]))
        for mus, geo, s in zip(model.muscles, muscles, sigma, strict=True):
            A = symbols.muscles[mus.name].A
            for f in geo.forces:
                if f.body == seg.name:
                    f_own += A * s * sub.generalized_force(f.body, f.at, f.force)
        block = natural_mass_block(m, xi, eta, J, symbols.segments[seg.name].l)
        acc = sp.Matrix([xdd[i] for i in idx])
        C_own = sp.Matrix([rows[k]]).jacobian(own)
        resid = block * acc - f_own + C_own.T * lam[k]
        # a child tied at an interior point of this segment pulls on it through its tie
        # multipliers: that force is known from λ̂ and must not be taken for the reaction
        n_len = len(model.segments)
        for t, jn in enumerate(layout.tied):
            if model.joint(jn).parent == seg.name:
                tie = sp.Matrix(rows[n_len + 2 * t : n_len + 2 * t + 2])
                lam_tie = sp.Matrix(lam[n_len + 2 * t : n_len + 2 * t + 2])
                resid += tie.jacobian(own).T * lam_tie
        reactions[seg.name] = resid[0:2, 0]
    return Equations(
        model=model,
        coords="natural",
        symbols=symbols,
        q=x,
        qd=xd,
        qdd=xdd,
        coordinate_names=names,
        support=support,
        sigma=sigma,
        mass_matrix=M,
        velocity_terms=sp.zeros(n, 1),
        gravity=fg,
        B=B,
        frames=frames,
        muscles=muscles,
        constraints=Phi,
        constraint_jacobian=C,
        constraint_rhs=rhs,
        constraint_names=cnames,
        layout=layout,
        reactions=reactions,
        multipliers=lam,
        derivation_seconds=time.perf_counter() - t0,
    )


def derive(model: Model, coords: str = "joint", **kwargs) -> Equations:
    """Derive the equations of ``model`` in coordinate set ``coords`` (one of
    ``joint``, ``relative``, ``natural``, ``absolute``)."""
    if coords in ("joint", "relative"):
        return derive_joint(model, coords, **kwargs)
    if coords == "natural":
        return derive_natural(model, **kwargs)
    if coords == "absolute":
        return derive_absolute(model, **kwargs)
    raise ValueError(f"unknown coordinate set {coords!r}; expected one of {COORDINATE_SETS}")
