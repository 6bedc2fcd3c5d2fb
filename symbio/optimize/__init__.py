"""Numerical static optimization of muscle forces (seed 004, sections 5–6, eqs. 20–25).

Works on per-frame numeric arrays, independent of how the matrices were computed:

* :class:`JointProblem` — eq. (20): ``B̄ σ = τ``, σ_min ≤ σ ≤ σ_max;
* :class:`NaturalProblem` — eq. (21): ``B̂ σ − Ĉᵀ λ̂ = b``, λ̂ free;
* :class:`Cost` — stress / force / power / relative (Σ(wσ)^p) and min–max;
* :class:`StaticOptimization` — LP (HiGHS), QP (DAQP / qpOASES / PROXQP) or NLP (IPOPT) through
  CasADi, per frame or as one block-diagonal trajectory problem, optional reserve actuators;
* :class:`PseudoInverse` — eq. (25) with bound-enforcing post-processing;
* :func:`check_kkt` — solver-independent optimality check.
"""

from symbio.optimize.cost import COST_KINDS, Cost
from symbio.optimize.kkt import KKTReport, check_kkt
from symbio.optimize.problem import JointProblem, NaturalProblem, problem_from_equations
from symbio.optimize.pseudoinverse import PseudoInverse, pseudoinverse
from symbio.optimize.solution import STATUSES, Solution
from symbio.optimize.static import ACTIVE_TOL, StaticOptimization

__all__ = [
    "ACTIVE_TOL",
    "COST_KINDS",
    "Cost",
    "JointProblem",
    "KKTReport",
    "NaturalProblem",
    "PseudoInverse",
    "STATUSES",
    "Solution",
    "StaticOptimization",
    "check_kkt",
    "problem_from_equations",
    "pseudoinverse",
]
