"""Joint coordinates by the projective scheme of seed 004 §3.1, shared by the sets whose
coordinates are one angle per segment (absolute angles φ, joint angles θ).

From p = g(q) + η(t) (eq. 8: the lumped centres of mass and angles of the segments),
D = ∂g/∂q (eq. 9/12), γ = Ḋq̇ + η̈; then eq. (10) projects the free-body equations of
:mod:`symbio.formulations.bodies`: M̄ = DᵀMD, d̄ = DᵀMγ, f̄_g = Dᵀf_g, B̄ = DᵀB. The
augmented coordinates z* open the joints for E* and λ* (eqs. 9, 11). B̄ is emitted from
the moment arms (invariant 1: the generalized force of a muscle on the joint angle θ_J is
r_J·F; θ = Tφ ⇒ B̄_φ = Tᵀ B̄_θ), which equals DᵀB (invariant 3, tested) and is cheaper.

Inverse dynamics M̄q̈ + d̄ − f̄_g is emitted in recursive Newton–Euler form: O(n) per frame
instead of O(n²) from the expanded DᵀMD — the structure RNEA exploits (DESIGN.md: "prefer
structure over expansion"). For segment i with proximal joint P, centre-of-mass offset
d_C = r_C − r_P and absolute angle φ (ω = φ̇, α = φ̈)::

    a_point = a_P + α R d − ω² d                      (d = point − P; R: +90° rotation)
    F_i     = m (a_C − g) − F_loads + Σ_children F_c      force on i from its parent
    τ_i     = J_C α + d_C × m (a_C − g) − M_loads + Σ_children (d_c × F_c + τ_c)

τ_i is the generalized force on the joint angle θ_i; on absolute angles, τ_φ = Tᵀ τ_θ.
The two sets differ only in φ(q), its rates and that last projection.
"""

from __future__ import annotations

from abc import abstractmethod
from typing import Any

from symbio.formulations._sympy import sp
from symbio.formulations.base import (
    Formulation,
    Lazy,
    ProjectedEquations,
    SupportMotion,
    applied_loads,
    local_point,
)
from symbio.formulations.bodies import body_coordinate_names, body_equations
from symbio.formulations.parameters import ModelSymbols
from symbio.geometry.algebra import symbolic
from symbio.geometry.frames import frames_from_angles

__all__ = ["ProjectiveFormulation"]


class ProjectiveFormulation(Formulation):
    """One angle per segment (in model order); subclasses say which angle: its absolute
    angle φ (:meth:`segment_angles`), its rates (:meth:`segment_rates`), and how a
    generalized force on the joint angles θ becomes one on q (:meth:`from_joint_angles`)."""

    @abstractmethod
    def segment_angles(self, q: list) -> dict[str, Any]:
        """The absolute angle φ of every body (the support: 0) as an expression of q."""

    @abstractmethod
    def segment_rates(self, i: int, omega_parent, alpha_parent, qd: list, qdd: list, let):
        """(φ̇, φ̈) of segment ``i`` from its parent's and q̇, q̈ (``let`` names an
        intermediate)."""

    @abstractmethod
    def from_joint_angles(self, tau_theta: Any) -> Any:
        """A generalized force on q from one on the joint angles θ (θ = Tφ ⇒ τ_φ = Tᵀτ_θ)."""

    # ------------------------------------------------------------------------ derivation
    def _derive(
        self, symbols: ModelSymbols, reaction_joints: list[str] | None = None
    ) -> ProjectedEquations:
        """The projected equations; z* opens the joints ``reaction_joints`` (default all).
        The expanded projections (D, γ, M̄, d̄, f̄_g, DᵀB, λ*, the reactions) are derived
        when first read (:class:`~symbio.formulations.base.Lazy`): the kernels are
        emitted from the structured programs below, which need none of them."""
        model = self.model
        support = SupportMotion.of(symbols)
        q, qd, qdd = self.coordinate_symbols()
        phi = self.segment_angles(q)
        frames = frames_from_angles(model, phi, tuple(support.r), symbols.joint_at, symbolic())
        muscles = self.muscle_geometry(symbols, frames)  # lengths, moment arms in q
        Bbar = self._moment_arm_distribution(symbols, muscles)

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
        E_star = sp.Matrix.hstack(*cols) if cols else sp.zeros(3 * len(model.segments), 0)
        sigma = self.sigma_symbols()
        made: dict[str, Any] = {}

        def projection() -> dict[str, Any]:
            """D, γ and the free bodies' M, f_g, B on p = g(q) + η(t) (eqs. 8, 9)."""
            if made:
                return made
            p_rows = []
            for seg in model.segments:
                _, xi, eta, _ = symbols.lumped_inertia(seg.name)
                rc = frames.point(seg.name, (xi, eta))
                p_rows += [rc[0], rc[1], phi[seg.name]]
            D = sp.Matrix(p_rows).jacobian(q)  # eq. (9)
            gamma = (D * sp.Matrix(qd)).jacobian(q) * sp.Matrix(qd)  # Ḋq̇
            if support.inputs:  # + η̈: the support acceleration on every x_C, y_C row
                eta_dd = []
                for _ in model.segments:
                    eta_dd += [support.rdd[0], support.rdd[1], 0]
                gamma += sp.Matrix(eta_dd)
            p_sym = [sp.Symbol(n, real=True) for n in body_coordinate_names(model)]
            core = body_equations(model, symbols, p_sym, support)
            on_q = dict(zip(p_sym, p_rows, strict=True))
            made.update(D=D, gamma=gamma, M=core.M.xreplace(on_q),
                        fg=core.f_g.xreplace(on_q), B=core.B.xreplace(on_q))
            return made

        def lambda_star() -> Any:
            """λ* = E*ᵀ[f_g + Bσ − M(Dq̈ + γ)] (eq. 11)."""
            c = projection()
            pdd = c["D"] * sp.Matrix(qdd) + c["gamma"]
            sigma_col = sp.Matrix(len(sigma), 1, list(sigma))  # (m, 1), also without muscles
            return E_star.T * (c["fg"] + c["B"] * sigma_col - c["M"] * pdd)

        eq = ProjectedEquations(
            model=model,
            formulation=self,
            symbols=symbols,
            q=q,
            qd=qd,
            qdd=qdd,
            coordinate_names=self.coordinate_names(),
            support=support,
            sigma=sigma,
            mass_matrix=Lazy(lambda: projection()["D"].T * projection()["M"] * projection()["D"]),
            velocity_terms=Lazy(
                lambda: projection()["D"].T * projection()["M"] * projection()["gamma"]),
            gravity=Lazy(lambda: projection()["D"].T * projection()["fg"]),
            B=Bbar,
            frames=frames,
            muscles=muscles,
            reactions={},
            D=Lazy(lambda: projection()["D"]),
            gamma=Lazy(lambda: projection()["gamma"]),
            E_star=E_star,
            lambda_star=Lazy(lambda_star),
            B_projected=Lazy(lambda: projection()["D"].T * projection()["B"]),  # eq. (10)
            reaction_joints=reaction_joints,
        )

        # λ* is the generalized force along z* of everything but the joint: minus the force
        # the parent exerts on the child subtree.
        def reactions() -> dict[str, Any]:
            lam = eq.lambda_star
            return {model.joint(jn).child: -lam[2 * k : 2 * k + 2, 0]
                    for k, jn in enumerate(reaction_joints)}

        eq.reactions = Lazy(reactions)
        return eq

    def _moment_arm_distribution(self, symbols: ModelSymbols, muscles) -> Any:
        """B̄ with column j = A_j × (signed moment arms of muscle j about each segment's
        parent joint), the generalized force on θ, brought to q."""
        model = self.model
        n, m = len(model.segments), len(model.muscles)
        B_rel = sp.zeros(n, m)
        for i, seg in enumerate(model.segments):
            joint = model.parent_joint(seg.name).name
            for j, (mus, geo) in enumerate(zip(model.muscles, muscles, strict=True)):
                if joint in geo.moment_arms:
                    B_rel[i, j] = symbols.muscles[mus.name].A * geo.moment_arms[joint]
        return self.from_joint_angles(B_rel)

    # ----------------------------------------------------------- structured kernels
    def inverse_dynamics_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """τ = M̄q̈ + d̄ − f̄_g (no muscles) as assignments to intermediate symbols and an
        output, in recursive Newton–Euler form (see the module docstring); the tests check
        it equals the projected form exactly."""
        tau, _, steps = self._newton_euler(eq)
        return tau, steps

    def velocity_terms_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """d̄ = DᵀMγ as the Newton–Euler recursion at q̈ = 0 without gravity and loads (γ
        holds the support's acceleration)."""
        tau, _, steps = self._newton_euler(eq, accelerations=False, gravity=False)
        return tau, steps

    def gravity_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """f̄_g = Dᵀf_g as minus the Newton–Euler recursion at rest: q̇ = q̈ = 0, the support
        not accelerating, gravity and the external loads only."""
        tau, _, steps = self._newton_euler(eq, velocities=False, accelerations=False,
                                           support=False)
        return -tau, steps

    def reactions_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """The force on each segment from its parent (λ*, eq. 11) as the Newton–Euler
        recursion's joint forces with the muscles' forces on each body (F = A σ per unit
        tension) among the applied ones."""
        if eq.reaction_joints != [j.name for j in self.model.joints]:
            return super().reactions_program(eq)
        _, force, steps = self._newton_euler(eq, muscles=True)
        return sp.Matrix([c for seg in self.model.segments for c in force[seg.name]]), steps

    def mass_matrix_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """M̄ by composite bodies (the composite-rigid-body algorithm, planar): a unit rate
        of joint j turns its child's subtree about the joint centre p_j, so for segment i
        in the subtree of j's child (its proximal joint i)

            M_θ[i, j] = Σ_{k ∈ sub(i)} J_k + m_k (c_k − p_j)·(c_k − p_i) = I_i + (p_i − p_j)·h_i

        with the subtree's inertia about p_i, I_i = Σ J_k + m_k |c_k − p_i|², and first
        moment h_i = Σ m_k (c_k − p_i), both accumulated from the leaves; zero where
        neither joint is the other's ancestor. On q: M̄ = Tᵀ M_θ T (θ = Tq). O(n²)
        operations where DᵀMD has O(n³). A moving joint centre also translates the
        subtree: the expanded form is emitted then."""
        model, symbols, frames = eq.model, eq.symbols, eq.frames
        if any(j.location is not None for j in model.joints):
            return super().mass_matrix_program(eq)
        alg = frames.alg
        steps, let, let2 = self.namer(symbols, "crb")
        segs = [s.name for s in model.segments]
        d_joint, d_com = {}, {}
        for seg in segs:
            j = model.parent_joint(seg)
            parent, fr = frames[j.parent], frames[seg]
            d_joint[seg] = let2(f"dj_{seg}", alg.sub(frames.joint_centre(j.name), parent.origin))
            _, xi, eta, _ = symbols.lumped_inertia(seg)
            d_com[seg] = let2(f"dC_{seg}", alg.sub(fr.point((xi, eta)), fr.origin))
        mass, h, inertia = {}, {}, {}
        for seg in reversed(segs):  # children after their parents in model order
            m, _, _, J = symbols.lumped_inertia(seg)
            mc, hc = m, alg.scale(m, d_com[seg])
            Ic = J + m * alg.dot(d_com[seg], d_com[seg])
            for child in segs:
                if model.parent_joint(child).parent == seg:
                    d = d_joint[child]  # p_child − p_seg
                    mc = mc + mass[child]
                    hc = alg.add(alg.add(hc, h[child]), alg.scale(mass[child], d))
                    Ic = (Ic + inertia[child] + 2 * alg.dot(d, h[child])
                          + mass[child] * alg.dot(d, d))
            mass[seg] = let(f"m_{seg}", mc)
            h[seg] = let2(f"h_{seg}", hc)
            inertia[seg] = let(f"I_{seg}", Ic)
        n = len(segs)
        M = sp.zeros(n, n)
        for i, seg in enumerate(segs):
            M[i, i] = inertia[seg]
            offset, node = (0, 0), seg
            while model.parent_joint(node).parent in segs:  # p_i − p_j up the chain
                parent = model.parent_joint(node).parent
                offset = let2(f"o_{seg}_{parent}", alg.add(offset, d_joint[node]))
                j = segs.index(parent)
                M[i, j] = M[j, i] = inertia[seg] + alg.dot(offset, h[seg])
                node = parent
        return self.from_joint_angles(self.from_joint_angles(M).T).T, steps

    def _newton_euler(
        self,
        eq: ProjectedEquations,
        *,
        velocities: bool = True,
        accelerations: bool = True,
        support: bool = True,
        gravity: bool = True,
        muscles: bool = False,
    ) -> tuple[Any, dict[str, tuple], list]:
        """The recursive Newton–Euler program (see the module docstring): (generalized force
        on q, the force on each segment from its parent, intermediate assignments). The
        switches leave out the rates, the accelerations q̈, the support's acceleration,
        gravity with the external loads, or put the muscles' forces in (``sigma``)."""
        model, symbols, frames = eq.model, eq.symbols, eq.frames
        alg = frames.alg
        steps, let, let2 = self.namer(symbols, "rne")
        zero = [sp.Integer(0)] * eq.n
        qd = list(eq.qd) if velocities else zero
        qdd = list(eq.qdd) if accelerations else zero

        sup = model.support.name
        omega: dict[str, Any] = {sup: sp.Integer(0)}
        alpha: dict[str, Any] = {sup: sp.Integer(0)}
        rdd = tuple(eq.support.rdd) if support else (0, 0)
        a_origin: dict[str, tuple] = {sup: rdd}
        a_com: dict[str, tuple] = {}
        d_com: dict[str, tuple] = {}
        d_joint: dict[str, tuple] = {}  # child joint offset on its parent, per child
        shift: dict[str, tuple] = {}  # ∂c_J/∂θ_J of a moving joint centre, per child
        g = (0, -symbols.g) if gravity else (0, 0)

        def acc(a_p, al, w, d):
            return alg.sub(alg.add(a_p, alg.scale(al, alg.perp(d))), alg.scale(w**2, d))

        for i, seg in enumerate(model.segments):
            j = model.parent_joint(seg.name)
            omega[seg.name], alpha[seg.name] = self.segment_rates(
                i, omega[j.parent], alpha[j.parent], qd, qdd, let
            )
            parent = frames[j.parent]
            d = alg.sub(frames.joint_centre(j.name), parent.origin)
            d_joint[seg.name] = d = let2(f"dj_{seg.name}", d)
            if j.parent == sup:
                a_p = a_origin[sup]
            else:
                a_p = acc(a_origin[j.parent], alpha[j.parent], omega[j.parent], d)
            if j.location is not None:  # a moving centre adds its motion relative to the parent
                d1, d2 = _centre_rates(frames, j)
                th_d = omega[seg.name] - omega[j.parent]
                th_dd = alpha[seg.name] - alpha[j.parent]
                d1 = shift[seg.name] = let2(f"dj1_{seg.name}", d1)
                a_p = alg.add(a_p, alg.add(
                    alg.scale(2 * omega[j.parent] * th_d, alg.perp(d1)),
                    alg.add(alg.scale(th_d**2, d2), alg.scale(th_dd, d1))))
            a_origin[seg.name] = let2(f"aP_{seg.name}", a_p)
            m, xi, eta, _ = symbols.lumped_inertia(seg.name)
            fr = frames[seg.name]
            dc = alg.sub(fr.point((xi, eta)), fr.origin)
            d_com[seg.name] = dc = let2(f"dC_{seg.name}", dc)
            a_com[seg.name] = let2(
                f"aC_{seg.name}", acc(a_origin[seg.name], alpha[seg.name], omega[seg.name], dc)
            )

        applied = applied_loads(symbols, frames) if gravity else []
        if muscles:  # every muscle force on a segment, F = A σ per unit tension
            for mus, geo, s in zip(model.muscles, eq.muscles, eq.sigma, strict=True):
                A = symbols.muscles[mus.name].A
                for f in geo.forces:
                    if f.body in frames.fixed:
                        continue
                    at = local_point(frames, f)
                    applied.append((f.body, at[0], at[1], A * s * f.force[0], A * s * f.force[1]))
        force: dict[str, tuple] = {}
        torque: dict[str, Any] = {}
        for seg in reversed(model.segments):
            m, _, _, J = symbols.lumped_inertia(seg.name)
            fr = frames[seg.name]
            inertial = alg.scale(m, alg.sub(a_com[seg.name], g))
            F = inertial
            tau = J * alpha[seg.name] + alg.cross(d_com[seg.name], inertial)
            for body, lxi, leta, fx, fy in applied:
                if body == seg.name:
                    f = (fx, fy)
                    F = alg.sub(F, f)
                    tau = tau - alg.cross(alg.sub(fr.point((lxi, leta)), fr.origin), f)
            for child in model.segments:
                if model.parent_joint(child.name).parent == seg.name:
                    F = alg.add(F, force[child.name])
                    lever = alg.cross(d_joint[child.name], force[child.name])
                    tau = tau + lever + torque[child.name]
            force[seg.name] = let2(f"F_{seg.name}", F)
            torque[seg.name] = let(f"tau_{seg.name}", tau)

        # the generalized force on θ_J: the moment about the centre, plus the force along
        # the centre's own motion when it moves (virtual work: δr_c = ∂c/∂θ δθ)
        tau_theta = sp.Matrix([
            torque[seg.name] + (alg.dot(force[seg.name], shift[seg.name])
                                if seg.name in shift else 0)
            for seg in model.segments
        ])
        return self.from_joint_angles(tau_theta), force, steps


def _centre_rates(frames, joint) -> tuple[tuple, tuple]:
    """(∂c/∂θ, ∂²c/∂θ²) of a moving joint centre c(θ), global, as expressions of q."""
    alg = frames.alg
    th = sp.Dummy("theta", real=True)
    loc = joint.location
    a1 = [sp.diff(f.value(th), th) for f in (loc.xi, loc.eta)]
    a2 = [sp.diff(v, th) for v in a1]
    at = {th: frames.relative_angle(joint.name)}
    a1 = tuple(v.xreplace(at) for v in a1)
    a2 = tuple(v.xreplace(at) for v in a2)
    parent = frames[joint.parent]
    if parent.global_offsets:
        return a1, a2
    return alg.local(parent.u, a1), alg.local(parent.u, a2)
