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
    ProjectedEquations,
    SupportMotion,
    applied_loads,
)
from symbio.formulations.bodies import body_coordinate_names, body_equations
from symbio.formulations.parameters import ModelSymbols
from symbio.geometry.algebra import symbolic
from symbio.geometry.frames import frames_from_angles
from symbio.model import ModelError
from symbio.model.names import identifier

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
        """The projected equations; z* opens the joints ``reaction_joints`` (default all)."""
        model = self.model
        support = SupportMotion.of(symbols)
        q, qd, qdd = self.coordinate_symbols()
        phi = self.segment_angles(q)
        frames = frames_from_angles(model, phi, tuple(support.r), symbols.joint_at, symbolic())

        # p = g(q) + η(t): the lumped centres of mass and angles (eq. 8)
        p_rows = []
        for seg in model.segments:
            _, xi, eta, _ = symbols.lumped_inertia(seg.name)
            rc = frames.point(seg.name, (xi, eta))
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

        # M, f_g, B of the free bodies, evaluated on p = g(q) + η(t)
        p_sym = [sp.Symbol(n, real=True) for n in body_coordinate_names(model)]
        core = body_equations(model, symbols, p_sym, support)
        on_q = dict(zip(p_sym, p_rows, strict=True))
        fg_p = core.f_g.xreplace(on_q)
        B_p = core.B.xreplace(on_q)
        M = core.M.xreplace(on_q)

        Mbar = D.T * M * D
        dbar = D.T * M * gamma
        fgbar = D.T * fg_p
        B_projected = D.T * B_p  # eq. (10): B̄ = DᵀB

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
        E_star = sp.Matrix.hstack(*cols) if cols else sp.zeros(len(p_rows), 0)
        sigma = self.sigma_symbols()
        pdd = D * sp.Matrix(qdd) + gamma
        sigma_col = sp.Matrix(len(sigma), 1, list(sigma))  # (m, 1), also without muscles
        lambda_star = E_star.T * (fg_p + B_p * sigma_col - M * pdd)  # eq. (11)
        # λ* is the generalized force along z* of everything but the joint: minus the force
        # the parent exerts on the child subtree.
        reactions = {
            model.joint(jn).child: -lambda_star[2 * k : 2 * k + 2, 0]
            for k, jn in enumerate(reaction_joints)
        }
        return ProjectedEquations(
            model=model,
            formulation=self,
            symbols=symbols,
            q=q,
            qd=qd,
            qdd=qdd,
            coordinate_names=self.coordinate_names(),
            support=support,
            sigma=sigma,
            mass_matrix=Mbar,
            velocity_terms=dbar,
            gravity=fgbar,
            B=Bbar,
            frames=frames,
            muscles=muscles,
            reactions=reactions,
            D=D,
            gamma=gamma,
            E_star=E_star,
            lambda_star=lambda_star,
            B_projected=B_projected,
            reaction_joints=reaction_joints,
        )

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

    # -------------------------------------------------------- recursive inverse dynamics
    def inverse_dynamics_program(self, eq: ProjectedEquations) -> tuple[Any, list]:
        """τ = M̄q̈ + d̄ − f̄_g (no muscles) as assignments to intermediate symbols and an
        output, in recursive Newton–Euler form (see the module docstring); the tests check
        it equals the projected form exactly."""
        model, symbols, frames = eq.model, eq.symbols, eq.frames
        alg = frames.alg
        steps: list[tuple[Any, Any]] = []
        taken = {p.name: f"'{p.key}' (kernel parameter)" for p in symbols.parameters}
        taken.update({n: f"'{k}' ({what})" if k else what for n, k, what in self.identifiers()})

        def let(name: str, expr: Any) -> Any:
            expr = sp.sympify(expr)
            if expr.is_Atom:
                return expr
            ident = f"rne_{identifier(name)}"
            if ident in taken:  # one name, one symbol: it would merge two quantities
                raise ModelError(
                    f"{taken[ident]} and an intermediate of the {self.name} inverse dynamics "
                    f"({name}) both make the identifier '{ident}'; rename one of the names "
                    "they are made of",
                    file=model.source,
                )
            taken[ident] = f"intermediate {name}"
            s = sp.Symbol(ident, real=True)
            steps.append((s, expr))
            return s

        def let2(name: str, v) -> tuple:
            return (let(f"{name}_x", v[0]), let(f"{name}_y", v[1]))

        sup = model.support.name
        omega: dict[str, Any] = {sup: sp.Integer(0)}
        alpha: dict[str, Any] = {sup: sp.Integer(0)}
        a_origin: dict[str, tuple] = {sup: tuple(eq.support.rdd)}
        a_com: dict[str, tuple] = {}
        d_com: dict[str, tuple] = {}
        d_joint: dict[str, tuple] = {}  # child joint offset on its parent, per child
        shift: dict[str, tuple] = {}  # ∂c_J/∂θ_J of a moving joint centre, per child
        g = (0, -symbols.g)

        def acc(a_p, al, w, d):
            return alg.sub(alg.add(a_p, alg.scale(al, alg.perp(d))), alg.scale(w**2, d))

        for i, seg in enumerate(model.segments):
            j = model.parent_joint(seg.name)
            omega[seg.name], alpha[seg.name] = self.segment_rates(
                i, omega[j.parent], alpha[j.parent], eq.qd, eq.qdd, let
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

        force: dict[str, tuple] = {}
        torque: dict[str, Any] = {}
        for seg in reversed(model.segments):
            m, _, _, J = symbols.lumped_inertia(seg.name)
            fr = frames[seg.name]
            inertial = alg.scale(m, alg.sub(a_com[seg.name], g))
            F = inertial
            tau = J * alpha[seg.name] + alg.cross(d_com[seg.name], inertial)
            for body, lxi, leta, fx, fy in applied_loads(symbols, frames):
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
        return self.from_joint_angles(tau_theta), steps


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
