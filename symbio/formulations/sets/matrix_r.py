"""Matrix-R (seed 001, eqs. 21–24): natural coordinates x with the velocity transformation
ẋ = R ż to the joint angles z = θ, giving equations in the minimal coordinates:

    Rᵀ M̂ R z̈ = Rᵀ [f̂_g + B̂ σ − M̂ Ṙż]                              (eq. 24)

R and Ṙż come, per frame, from the velocity and acceleration problems (never solved
symbolically, ../shared/DESIGN.md "Expression swell"): with Θ(x) the joint angles as
functions of x (the angles between the segments' axes) and Θ_x = ∂Θ/∂x, the square
matrix A = [Ĉ; Θ_x] gives

    A ẋ = [−Φ̂_t; ż]              ⇒  R = A⁻¹ [0; I]
    A ẍ = [c; z̈ − Θ̇_x ẋ]         ⇒  Ṙż (+ the support's share) = A⁻¹ [c; −Θ̇_x ẋ]

(c the right-hand side of Ĉ ẍ = c). The kernels emit A and [c; −Θ̇_x ẋ] beside the natural
coordinates' matrices; the runtime solves them. Static optimization is then eq. (20) with
B̄ = Rᵀ B̂ and τ = Rᵀ(M̂ ẍ − f̂_g); the joint reactions come from the natural equations with
λ̂ from Ĉᵀ λ̂ = B̂ σ − (M̂ ẍ − f̂_g) (consistent exactly when Rᵀ of it vanishes, since
range Ĉᵀ = null Rᵀ).

>>> from symbio.model import load_model
>>> eq = MatrixR(load_model("upper_limb")).derive()
>>> eq.velocity_matrix.shape, eq.independent_names
((6, 6), ['theta_S', 'theta_E'])
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from symbio.formulations._sympy import sp
from symbio.formulations.base import ConstrainedEquations, FrameEquations, KernelSpec
from symbio.formulations.parameters import ModelSymbols
from symbio.formulations.sets.natural import Natural

__all__ = ["MatrixR", "MatrixREquations", "ProjectedNumbers"]


@dataclass(repr=False, eq=False)  # as Equations: repr names, == is identity
class MatrixREquations(ConstrainedEquations):
    """The natural coordinates' equations with Θ(x), A = [Ĉ; Θ_x] and the acceleration
    right-hand side [c; −Θ̇_x ẋ]."""

    independent_names: list[str] = field(default_factory=list)
    joint_angles: Any = None
    velocity_matrix: Any = None
    acceleration_rhs: Any = None

    def matrices(self) -> dict[str, Any]:
        out = super().matrices()
        out.update(
            joint_angles=self.joint_angles,
            velocity_matrix=self.velocity_matrix,
            acceleration_rhs=self.acceleration_rhs,
        )
        return out


@dataclass
class ProjectedNumbers:
    """Eq. (24) per frame, in numbers: M̄ = RᵀM̂R (K, n, n), d̄ = RᵀM̂ Ṙż (K, n),
    f̄_g = Rᵀ f̂_g (K, n), B̄ = RᵀB̂ (K, n, m), and R (K, N, n)."""

    mass_matrix: np.ndarray
    velocity_terms: np.ndarray
    gravity: np.ndarray
    B: np.ndarray
    R: np.ndarray


class MatrixR(Natural):
    """Natural coordinates projected on the joint angles by ẋ = R ż (seed 001)."""

    name = "matrix_r"
    title = "matrix-R: natural coordinates with ẋ = R ż to the joint angles (seed 001)"
    order = 50

    def equation_row_names(self) -> list[str]:
        """The rows of Rᵀ(…) are the equations of the joint angles z = θ."""
        return [f"theta_{self.model.parent_joint(s.name).name}" for s in self.model.segments]

    def _derive(self, symbols: ModelSymbols) -> MatrixREquations:
        nat = super()._derive(symbols)
        model, frames = self.model, nat.frames
        x, xd = nat.q, nat.qd
        theta = sp.Matrix(
            [frames.relative_angle(model.parent_joint(s.name).name) for s in model.segments]
        )
        Theta_x = theta.jacobian(x)
        A = sp.Matrix.vstack(nat.constraint_jacobian, Theta_x)
        Theta_dot_x_xd = nat.support.time_derivative(Theta_x * sp.Matrix(xd), x, xd)
        rhs = sp.Matrix.vstack(nat.constraint_rhs, -Theta_dot_x_xd)
        # the fields as they are (a Lazy one stays lazy)
        fields = {f: object.__getattribute__(nat, f) for f in nat.__dataclass_fields__}
        fields["formulation"] = self
        return MatrixREquations(
            **fields,
            independent_names=[f"theta_{model.parent_joint(s.name).name}" for s in model.segments],
            joint_angles=theta,
            velocity_matrix=A,
            acceleration_rhs=rhs,
        )

    # ------------------------------------------------------------------------ kernels
    def _static_extra(self, eq: MatrixREquations) -> list[tuple[str, Any]]:
        return [("C", eq.constraint_jacobian), ("A", eq.velocity_matrix)]

    def _extra_kernels(self, eq: MatrixREquations) -> list[KernelSpec]:
        return super()._extra_kernels(eq) + [
            KernelSpec(
                "velocity_matrix",
                "A = [C; dTheta/dx] of the velocity problem A xd = [-Phi_t; zd] (R = A^-1 [0; I])",
                ("q", "s", "params"),
                [("A", eq.velocity_matrix)],
            ),
            KernelSpec(
                "acceleration_rhs",
                "[c; -(dTheta/dx)' xd] of the acceleration problem (A^-1 of it: Rd zd)",
                ("q", "qd", "s", "params"),
                [("a", eq.acceleration_rhs)],
            ),
        ]

    # ------------------------------------------------------------------------ runtime
    def _velocity_transformation(self, A: np.ndarray) -> np.ndarray:
        """R = A⁻¹ [0; I] per frame, (K, N, n)."""
        K, N, _ = A.shape
        n = self.model.dof
        E = np.zeros((K, N, n))
        E[:, N - n :, :] = np.eye(n)
        return np.linalg.solve(A, E)

    def frame_equations(self, kernels, trajectory, params=None) -> FrameEquations:
        """Eq. (20) with B̄ = RᵀB̂ and τ = Rᵀ(M̂ẍ − f̂_g)."""
        q, qd, qdd = self.coordinates(trajectory)
        b, B, _C, A = self.kernel(kernels, "static_terms")(
            q, qd, qdd, trajectory.support_inputs(), params=params
        )
        Rt = np.swapaxes(self._velocity_transformation(A), 1, 2)
        return FrameEquations(Rt @ B, (Rt @ b)[:, :, 0])

    def _symbolic_terms(self, functions):
        """Eq. (20) with B̄ = RᵀB̂, rhs = Rᵀ(M̂ẍ − f̂_g), R = A⁻¹[0; I] by ``casadi.solve``
        (a numeric solve of the frame's A, as :meth:`frame_equations`)."""
        import casadi as ca

        n = self.model.dof

        def terms(q, qd, qdd, s, params):
            b, B, _C, A = self.function(functions, "static_terms")(q, qd, qdd, s, params)
            N = A.shape[0]
            E = ca.vertcat(ca.DM.zeros(N - n, n), ca.DM.eye(n))
            Rt = ca.solve(A, E).T
            return ca.mtimes(Rt, B), ca.mtimes(Rt, b), None

        return terms

    def projected(self, kernels, trajectory, params=None) -> ProjectedNumbers:
        """M̄, d̄, f̄_g, B̄ of eq. (24) per frame (for checks against the other sets)."""
        q, qd, _ = self.coordinates(trajectory)
        s = trajectory.support_inputs()
        M = self.kernel(kernels, "mass_matrix")(q, params=params)
        fg = self.kernel(kernels, "gravity")(
            *((q, s) if self.model.external_loads else (q,)), params=params)[:, :, 0]
        B = self.kernel(kernels, "muscle_matrix")(q, s, params=params)
        A = self.kernel(kernels, "velocity_matrix")(q, s, params=params)
        a = self.kernel(kernels, "acceleration_rhs")(q, qd, s, params=params)
        R = self._velocity_transformation(A)
        Rt = np.swapaxes(R, 1, 2)
        bias = np.linalg.solve(A, a)[:, :, 0]  # Ṙż and the support's share of ẍ
        return ProjectedNumbers(
            mass_matrix=Rt @ M @ R,
            velocity_terms=np.einsum("kin,kn->ki", Rt @ M, bias),
            gravity=np.einsum("kin,kn->ki", Rt, fg),
            B=Rt @ B,
            R=R,
        )

    def multipliers(self, kernels, trajectory, sigma: np.ndarray, params=None) -> np.ndarray:
        """λ̂ (K, L) of the natural equations for stresses ``sigma``: the least-squares
        solution of Ĉᵀ λ̂ = B̂ σ − (M̂ ẍ − f̂_g)."""
        q, qd, qdd = self.coordinates(trajectory)
        b, B, C, _A = self.kernel(kernels, "static_terms")(
            q, qd, qdd, trajectory.support_inputs(), params=params
        )
        r = np.einsum("kim,km->ki", B, sigma) - b[:, :, 0]
        Ct = np.swapaxes(C, 1, 2)
        # normal equations (Ĉ Ĉᵀ) λ̂ = Ĉ r: Ĉ has full row rank
        return np.linalg.solve(C @ Ct, np.einsum("kli,ki->kl", C, r)[:, :, None])[:, :, 0]

    def reactions(self, kernels, trajectory, sigma, multipliers=None, params=None):
        """The natural reactions, with λ̂ from :meth:`multipliers` unless given."""
        if multipliers is None:
            multipliers = self.multipliers(kernels, trajectory, np.nan_to_num(sigma), params)
        return super().reactions(kernels, trajectory, sigma, multipliers, params)
