"""The derived matrices of the upper limb equal the paper's closed forms (seed 004):
D of eq. (12), M̂, f̂_g and Ĉᵀ of eqs. (15)–(16), M = diag(m, m, J) of eq. (2), and the
natural-coordinate layout x = (S, E, W) with the constraints of eq. (14)."""

from __future__ import annotations

import sympy as sp

from symbio.formulations import derive
from symbio.model import load_model

MODEL = load_model("upper_limb")


def _is_zero(m: sp.Matrix) -> bool:
    return all(sp.simplify(e) == 0 for e in m)


def test_D_equals_eq12():
    eq = derive(MODEL, "joint")
    s = eq.symbols.segments
    p1, p2 = eq.q
    xi1, eta1, l1 = s["S1"].xi_C, s["S1"].eta_C, s["S1"].l
    xi2, eta2 = s["S2"].xi_C, s["S2"].eta_C
    D_paper = sp.Matrix(
        [
            [xi1 * sp.cos(p1) - eta1 * sp.sin(p1), 0],
            [xi1 * sp.sin(p1) + eta1 * sp.cos(p1), 0],
            [1, 0],
            [l1 * sp.cos(p1), xi2 * sp.cos(p2) - eta2 * sp.sin(p2)],
            [l1 * sp.sin(p1), xi2 * sp.sin(p2) + eta2 * sp.cos(p2)],
            [0, 1],
        ]
    )
    assert _is_zero(eq.D - D_paper)
    E_paper = sp.Matrix([[0, 0], [0, 0], [0, 0], [1, 0], [0, 1], [0, 0]])
    # the E* columns of the elbow (the paper opens only E)
    k = eq.reaction_joints.index("E")
    assert eq.E_star[:, 2 * k : 2 * k + 2] == E_paper


def test_natural_layout_and_constraints_eq14():
    eq = derive(MODEL, "natural")
    assert eq.coordinate_names == ["x_S", "y_S", "x_S1_end", "y_S1_end", "x_S2_end", "y_S2_end"]
    x1, y1, x2, y2, x3, y3 = eq.q
    l1, l2 = eq.symbols.segments["S1"].l, eq.symbols.segments["S2"].l
    xs, ys = eq.support.r
    Phi_paper = sp.Matrix(
        [
            (x2 - x1) ** 2 + (y2 - y1) ** 2 - l1**2,
            (x3 - x2) ** 2 + (y3 - y2) ** 2 - l2**2,
            x1 - xs,
            y1 - ys,
        ]
    )
    # our driver rows read r_P − r_S, the paper's x₁ − x_Sd: the same constraint
    assert _is_zero(eq.constraints - Phi_paper)
    CT_paper = sp.Matrix(
        [
            [2 * (x1 - x2), 0, 1, 0],
            [2 * (y1 - y2), 0, 0, 1],
            [2 * (x2 - x1), 2 * (x2 - x3), 0, 0],
            [2 * (y2 - y1), 2 * (y2 - y3), 0, 0],
            [0, 2 * (x3 - x2), 0, 0],
            [0, 2 * (y3 - y2), 0, 0],
        ]
    )
    assert _is_zero(eq.constraint_jacobian.T - CT_paper)


def test_natural_mass_matrix_and_gravity_eq15_16():
    eq = derive(MODEL, "natural")
    s = eq.symbols.segments
    g = eq.symbols.g
    terms = {}
    for i, name in ((1, "S1"), (2, "S2")):
        m, l, xi, eta, J = s[name].m, s[name].l, s[name].xi_C, s[name].eta_C, s[name].J_C
        # j_i = I_i / l_i² with I_i the inertia about the proximal basic point
        terms[i] = (m, m * xi / l, m * eta / l, (J + m * (xi**2 + eta**2)) / l**2)
    (m1, mu1, v1, j1), (m2, mu2, v2, j2) = terms[1], terms[2]
    M_paper = sp.Matrix(
        [
            [m1 - 2 * mu1 + j1, 0, mu1 - j1, -v1, 0, 0],
            [0, m1 - 2 * mu1 + j1, v1, mu1 - j1, 0, 0],
            [mu1 - j1, v1, j1 + m2 - 2 * mu2 + j2, 0, mu2 - j2, -v2],
            [-v1, mu1 - j1, 0, j1 + m2 - 2 * mu2 + j2, v2, mu2 - j2],
            [0, 0, mu2 - j2, v2, j2, 0],
            [0, 0, -v2, mu2 - j2, 0, j2],
        ]
    )
    assert _is_zero(eq.mass_matrix - M_paper)
    fg_paper = sp.Matrix(
        [v1 * g, -(m1 - mu1) * g, -(v1 - v2) * g, -(mu1 - mu2 + m2) * g, -v2 * g, -mu2 * g]
    )
    assert _is_zero(eq.gravity - fg_paper)


def test_absolute_mass_matrix_eq2():
    eq = derive(MODEL, "absolute")
    s = eq.symbols.segments
    M = sp.diag(s["S1"].m, s["S1"].m, s["S1"].J_C, s["S2"].m, s["S2"].m, s["S2"].J_C)
    assert eq.mass_matrix == M
    fg = sp.Matrix([0, -s["S1"].m * eq.symbols.g, 0, 0, -s["S2"].m * eq.symbols.g, 0])
    assert _is_zero(eq.gravity - fg)
