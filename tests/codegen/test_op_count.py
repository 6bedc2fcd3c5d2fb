"""The operation counts of the generated kernels (``symbio.codegen.printers.op_count``,
once per distinct subexpression) are SymPy's ``count_ops`` of the expression trees, exactly;
the committed packages' manifests (tests/codegen/test_emission.py) record them."""

from __future__ import annotations

import random

import pytest
import sympy as sp

from symbio.codegen.printers import inlined_op_count, op_count

x, y, z = sp.symbols("x y z")
f = sp.Function("f")

CASES = [
    0, 1, -1, sp.Rational(-1, 3), sp.Rational(2, 5), x, -x, x - y, -x - y, -x + y, x / y,
    -x / y, 2 / x, -2 / x, x**-1, sp.exp(x), sp.E, sp.exp(-x) * y, sp.sqrt(x + y),
    1 / sp.sqrt(x), sp.Max(x, y, z), sp.Min(x, -y), sp.Abs(x - y), sp.atan2(y, x),
    sp.Piecewise((x, x > 0), (-x, True)), f(x) + 1, sp.sin(x) ** 2 * sp.cos(y) / (1 + x),
    (x + y) ** 3 - 2 * (x - y) / z, x * y * z - x / 3 + sp.Rational(2, 5) * y,
    sp.Derivative(f(x), x), sp.sign(x) * x, -3 * x * y / (z - 1), sp.pi * x - sp.E,
]


@pytest.mark.parametrize("expr", CASES, ids=str)
def test_listed_expressions(expr):
    assert op_count([expr]) == sp.count_ops(expr)


def test_random_expressions_and_shared_subexpressions():
    rng = random.Random(13)
    atoms = [x, y, z, sp.Integer(2), sp.Rational(-1, 2), sp.Integer(-3), sp.pi, sp.E]

    def rnd(depth: int) -> sp.Expr:
        if depth == 0:
            return rng.choice(atoms)
        a, b = rnd(depth - 1), rnd(depth - 1)
        return rng.choice([a + b, a - b, a * b, a / b, a**2, sp.sin(a), sp.cos(a) * b, -a,
                           sp.sqrt(a) + b, sp.exp(a - b)])

    exprs = [rnd(rng.randrange(1, 6)) for _ in range(400)]
    for e in exprs:
        assert op_count([e]) == sp.count_ops(e), e
    assert op_count(exprs) == sum(sp.count_ops(e) for e in exprs)
    # a subexpression used many times counts at every use (the tree, not the DAG)
    s = sp.sin(x) * y + z
    tree = (s + 1) * (s - 1) / (s**2 + 2)
    assert op_count([tree]) == sp.count_ops(tree) > 3 * sp.count_ops(s)


def test_counts_from_a_program_equal_the_trees_it_stands_for():
    """``inlined_op_count`` of a program (temporaries used several times, a named
    intermediate counted once) equals count_ops of the trees with every temporary written
    out as it stands (substituted without re-evaluation; sums, products and functions of
    positive terms: count_ops groups a quotient's factors and a negated term's sign across
    nodes, where the two counts may differ by one per use), and the program's own count is
    the sum over its lines."""
    rng = random.Random(7)
    atoms = [x, y, z, sp.Integer(3)]
    for _ in range(200):
        temps = [sp.Symbol(f"t{i}") for i in range(6)]
        assignments, pool = [], list(atoms)
        for t in temps:
            a, b = rng.choice(pool), rng.choice(pool)
            assignments.append((t, rng.choice([a + b, a * b, sp.sin(a) * b, sp.cos(a + b)])))
            pool.append(t)
        named = sp.Symbol("rne_w")
        assignments.append((named, temps[-1] * temps[2] + 1))
        outputs = [pool[-1] * named + temps[0], temps[3] ** 2 + temps[1]]
        full: dict = {}
        with sp.evaluate(False):
            for t, e in assignments[:-1]:
                full[t] = e.xreplace(full)
            trees = [e.xreplace(full) for e in outputs] + [assignments[-1][1].xreplace(full)]
        expect = sum(sp.count_ops(e) for e in trees)
        inlined, program = inlined_op_count(assignments, outputs, set(temps))
        assert inlined == expect
        assert program == sum(sp.count_ops(e) for _, e in assignments) + sum(
            sp.count_ops(e) for e in outputs)
