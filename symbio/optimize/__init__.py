"""Numerical static optimization of muscle forces (seed 004, sections 5–6, eqs. 20–25).

Works on per-frame numeric arrays, independent of how the matrices were computed:

* :class:`JointProblem` — eq. (20): ``B̄ σ = τ``, σ_min ≤ σ ≤ σ_max;
* :class:`NaturalProblem` — eq. (21): ``B̂ σ − Ĉᵀ λ̂ = b``, λ̂ free;
* :class:`Cost` — stress / force / power / relative (Σ(wσ)^p) and min–max;
* :class:`StaticOptimization` — LP (HiGHS), QP (a batched active-set method in NumPy, then
  DAQP / qpOASES / PROXQP) or NLP (IPOPT) through CasADi, per frame or as one
  block-diagonal trajectory problem, optional reserve actuators;
* :class:`PseudoInverse` — eq. (25) with bound-enforcing post-processing;
* :func:`check_kkt` — solver-independent optimality check.

Which solver takes what. The LP (HiGHS) and QP classes take the kernels' numbers: they
need matrices per frame, and the per-frame B, rhs (C) of the problem are exactly that. The
NLPs (IPOPT, sqpmethod; per frame and whole trajectory) take the formulation's emitted
CasADi functions: a problem may carry a :class:`SymbolicSource` — its equations as CasADi
expressions of each frame's kernel arguments θ = (q, q̇, q̈, s, params), from the kernel
package's CasADi target (``<set>_static_terms``, ``<set>_muscle_velocities``) — and the
NLP is then built from it, with θ, the scalings and the cost coefficients as parameters
(:mod:`symbio.optimize.backends.nlp`). It is the same scaled problem, so the same
solution; one derivation serves every printer and every consumer (C and NumPy for the
numbers, CasADi for the NLPs, ../shared/DESIGN.md). :func:`symbio.solve.build_problem`
attaches the source whenever the package has its CasADi target; problems built from arrays
have none and get the NLP from the numbers. Every returned frame is verified on the
numbers either way; ``Solution.info["nlp_source"]`` says which NLP was built.
"""

from symbio.optimize.capacity import Capacity, capacity
from symbio.optimize.cost import COST_KINDS, Cost
from symbio.optimize.kkt import KKTReport, check_kkt
from symbio.optimize.problem import (
    JointProblem,
    NaturalProblem,
    SymbolicEquations,
    SymbolicSource,
    problem_from_equations,
)
from symbio.optimize.pseudoinverse import PseudoInverse, pseudoinverse
from symbio.optimize.solution import STATUSES, Solution
from symbio.optimize.static import ACTIVE_TOL, StaticOptimization

__all__ = [
    "ACTIVE_TOL",
    "COST_KINDS",
    "Capacity",
    "Cost",
    "JointProblem",
    "KKTReport",
    "NaturalProblem",
    "PseudoInverse",
    "STATUSES",
    "Solution",
    "StaticOptimization",
    "SymbolicEquations",
    "SymbolicSource",
    "capacity",
    "check_kkt",
    "problem_from_equations",
    "pseudoinverse",
]
