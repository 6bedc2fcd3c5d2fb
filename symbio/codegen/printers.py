"""Language printers: common-subexpression elimination, then straight-line code in C,
NumPy and CasADi — the second codegen layer. ``doprint``-style functions return source
text, so emission is testable without compiling.

Arguments are unpacked into locals named ``<vector>_<index>`` (``q_0``, ``p_12``) and
CSE temporaries are ``t0, t1, …``, identically in every target.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from symbio.codegen.functions import Kernel
from symbio.model.functions import lower_splines

#: every printer writes a sum's terms and a product's factors in the order SymPy keeps
#: them (its canonical argument order: deterministic), not sorted again for reading —
#: sorting every sum of a large kernel took a third of its printing
PRINT_SETTINGS = {"order": "none"}


@dataclass
class StraightLine:
    """A kernel after CSE: temporaries in order, then the flattened outputs."""

    kernel: Kernel
    temporaries: list[tuple[sp.Symbol, sp.Expr]]
    outputs: list[list[sp.Expr]]  # per output, row-major entries
    local_names: dict[sp.Symbol, str]


def op_count(exprs) -> int:
    """Number of operations in a list of expressions: SymPy's ``count_ops`` of each (the
    expression as a tree: a shared subexpression counts at every use), summed — computed
    once per distinct subexpression (:func:`_tree_ops`), not by walking the tree, which
    for large kernels (a 20-segment chain in joint angles) took most of the generation."""
    memo: dict[sp.Basic, int] = {}
    total = 0
    for e in exprs:
        e = sp.sympify(e)
        if isinstance(e, sp.Expr) and not e.is_Relational:
            total += _tree_ops(e, memo)
        else:
            total += int(sp.count_ops(e))
    return total


def _node_ops(a: sp.Basic) -> tuple[int, list[sp.Basic]]:
    """What SymPy's ``count_ops`` (1.12–1.14) does with one node ``a`` of an expression:
    the operations it counts there and the nodes it goes on to (step for step its loop; a
    node's count does not depend on where it sits, so the tree's count is the sum over its
    nodes, each counted with its multiplicity)."""
    from sympy.core.operations import LatticeOp
    from sympy.simplify.radsimp import fraction

    local = 0
    if a.is_Rational:
        if a is not sp.S.One:
            return (1 if a.p < 0 else 0) + (1 if a.q != 1 else 0), []
    elif a.is_Mul or a.is_MatMul:
        if _coeff_isneg(a):
            local += 1  # NEG
            a = a.as_two_terms()[1] if a.args[0] is sp.S.NegativeOne else -a
        n, d = fraction(a)
        if n.is_Integer:
            return local + 1 + (1 if n < 0 else 0), [d]  # DIV (and NEG)
        if d is not sp.S.One:
            return local + 1, ([d] if not d.is_Integer else []) + [n]  # DIV
    elif a.is_Add or a.is_MatAdd:
        aargs = list(a.args)
        children = []
        negs = 0
        for ai in aargs:
            if _coeff_isneg(ai):
                negs += 1
                children.append(-ai)
            else:
                children.append(ai)
        local += len(aargs) - 1  # ADD or SUB between the terms (SUB − ADD relabels)
        if negs == len(aargs):
            local += 1  # NEG
        return local, children
    if a.is_Pow and a.exp is sp.S.NegativeOne:
        return local + 1, [a.base]  # DIV
    if a == sp.S.Exp1:
        return local + 1, []  # EXP
    if a.is_Pow and a.base == sp.S.Exp1:
        return local + 1, [a.exp]  # EXP
    if a.is_Mul or isinstance(a, LatticeOp):
        local += len(a.args) - 1
    elif a.args and (a.is_Pow or a.is_Function or isinstance(a, (sp.Derivative, sp.Integral,
                                                                   sp.Sum))):
        local += 1
    return local, ([] if a.is_Symbol else list(a.args))


def _coeff_isneg(a: sp.Basic) -> bool:
    from sympy.core.function import _coeff_isneg as isneg

    return bool(isneg(a))


def _tree_ops(root: sp.Basic, memo: dict[sp.Basic, int]) -> int:
    """``count_ops(root)`` as the sum of :func:`_node_ops` over the tree, each distinct
    subexpression evaluated once (``memo``), without recursion."""
    pending: dict[sp.Basic, tuple[int, list[sp.Basic]]] = {}
    stack = [root]
    while stack:
        a = stack[-1]
        if a in memo:
            stack.pop()
            continue
        info = pending.get(a)
        if info is None:
            info = pending[a] = _node_ops(a)
        todo = [c for c in info[1] if c not in memo]
        if todo:
            stack.extend(todo)
            continue
        memo[a] = info[0] + sum(memo[c] for c in info[1])
        del pending[a]
        stack.pop()
    return memo[root]


def inlined_op_count(assignments: list[tuple[sp.Symbol, sp.Expr]], outputs: list,
                     temporaries: set) -> tuple[int, int]:
    """(inlined, program): the operations of a CSE'd program with its ``temporaries``
    written out again at every use — the count of the expression trees it came from —
    computed from the program itself (each temporary's inlined count once, times its
    uses; assignments that are not temporaries, the named intermediates of a structured
    form, count once), and the program's own operations (:func:`op_count` of its
    assignments and outputs)."""
    from collections import Counter

    full: dict[sp.Basic, int] = {}
    program = 0

    def inlined(expr) -> int:
        nonlocal program
        expr = sp.sympify(expr)
        uses: Counter = Counter()
        stack = [expr]
        while stack:  # the CSE'd expressions are small trees: walk them whole
            a = stack.pop()
            if a in temporaries:
                uses[a] += 1
            else:
                stack.extend(a.args)
        own = op_count([expr])
        program += own
        return own + sum(n * full[t] for t, n in uses.items())

    total = 0
    for sym, expr in assignments:
        n = inlined(expr)
        if sym in temporaries:
            full[sym] = n
        else:
            total += n
    total += sum(inlined(e) for e in outputs)
    return total, program


#: the key of ``known`` (:func:`straight_line`) holding the next temporary's number
NEXT_TEMPORARY = "next temporary"


def straight_line(
    kernel: Kernel,
    substitutions: dict | None = None,
    known: dict[str, StraightLine] | None = None,
) -> StraightLine:
    """CSE over all outputs of ``kernel`` jointly; records op counts on the kernel.

    ``substitutions`` bakes values in (e.g. parameter defaults) before the CSE. ``known``
    holds the programs of kernels already written (by name): an output the kernel takes
    from one of them (``kernel.parts``: ``static_terms``' τ and B) is that program again,
    not a second CSE of the same expressions.
    """
    if known and kernel.parts and all(src in known for src in kernel.parts.values()):
        return _composed(kernel, substitutions, known)
    flat: list[sp.Expr] = []
    sizes = []
    for out in kernel.outputs:
        entries = list(out.matrix)
        if substitutions:
            entries = [sp.sympify(e).xreplace(substitutions) for e in entries]
        flat += entries
        sizes.append(len(entries))
    inter = kernel.intermediates
    inter_exprs = [e.xreplace(substitutions) if substitutions else e for _, e in inter]
    # temporaries are numbered on from the kernels written before (``known``): no two
    # kernels of a package share a temporary's name, so a program can be reused whole
    start = known.get(NEXT_TEMPORARY, 0) if known is not None else 0
    temps_gen = sp.numbered_symbols("t", start=start)
    # order "none": the temporaries in the order the traversal meets them (deterministic:
    # SymPy keeps every sum's and product's arguments in its canonical order); SymPy's
    # "canonical" sorts them by size, which for large kernels took most of the CSE.
    # Named intermediates (a structured program) are CSE'd on their own, once for every
    # kernel written in the same ones (``known``), then the outputs over them.
    if inter:
        key = ("intermediates", tuple(zip([s for s, _ in inter], inter_exprs, strict=True)))
        if known is not None and key in known:
            head, inter_reduced = known[key]
        else:
            head, inter_reduced = _cse(inter_exprs, temps_gen)
            if known is not None:
                known[key] = (head, inter_reduced)
        start = _next_temporary(head, start)
        tail, reduced = _cse(flat, sp.numbered_symbols("t", start=start))
        replacements = list(head) + list(tail)
        reduced_all = list(inter_reduced) + list(reduced)
    else:
        replacements, reduced_all = _cse(flat, temps_gen)
    if known is not None:
        known[NEXT_TEMPORARY] = _next_temporary(replacements, start)
    reduced = reduced_all[len(inter) :]
    temporaries = {t for t, _ in replacements}
    assignments = _topological(
        list(replacements) + [(s, e) for (s, _), e in zip(inter, reduced_all, strict=False)]
    )
    assignments = _live(assignments, reduced)
    # spline calls (moving joint centres and path points) become their Piecewise cubics
    # now, after the CSE: each distinct call is evaluated once
    assignments = [(s, lower_splines(e)) for s, e in assignments]
    reduced = [lower_splines(e) for e in reduced]
    # before CSE (the temporaries written out) and after, both from the program: the
    # expanded trees are never walked
    kernel.op_count, kernel.op_count_cse = inlined_op_count(assignments, reduced, temporaries)
    replacements = assignments
    outputs, k = [], 0
    for n in sizes:
        outputs.append(reduced[k : k + n])
        k += n
    return StraightLine(kernel, replacements, outputs, _local_names(kernel, replacements))


def _next_temporary(assignments: list[tuple[sp.Symbol, sp.Expr]], start: int) -> int:
    """The number after the last temporary t<k> of ``assignments`` (at least ``start``)."""
    return max([start, *(int(t.name[1:]) + 1 for t, _ in assignments
                         if t.name.startswith("t") and t.name[1:].isdigit())])


def _local_names(kernel: Kernel, assignments: list[tuple[sp.Symbol, sp.Expr]]) -> dict:
    """The printed name of every symbol of a program: ``<vector>_<index>`` for the
    arguments, its own for a temporary or named intermediate."""
    names: dict[sp.Symbol, str] = {}
    for vec, syms in kernel.args.items():
        for i, s in enumerate(syms):
            if s in names:  # symbio.formulations.identifiers keeps names apart
                raise ValueError(f"{kernel.name}: symbol {s} is both {names[s]} and {vec}_{i}")
            names[s] = f"{vec}_{i}"
    for t, _ in assignments:
        names[t] = t.name
    return names


def _composed(kernel: Kernel, substitutions, known: dict[str, StraightLine]) -> StraightLine:
    """``kernel`` from the programs of its parts and one CSE of its other outputs, one
    after the other (their temporaries are numbered apart), named intermediates once."""
    import dataclasses

    rest = [o for o in kernel.outputs if o.name not in kernel.parts]
    programs: list[tuple[StraightLine, list[str]]] = []
    for src in dict.fromkeys(kernel.parts.values()):
        programs.append((known[src], [o for o, s in kernel.parts.items() if s == src]))
    if rest:
        exprs = [e for o in rest for e in o.matrix]
        inter = _live(list(kernel.intermediates), exprs)  # only what the rest reads
        sub = dataclasses.replace(kernel, outputs=rest, parts={}, intermediates=inter)
        programs.append((straight_line(sub, substitutions, known), [o.name for o in rest]))
    assignments: list[tuple[sp.Symbol, sp.Expr]] = []
    values: dict[sp.Symbol, sp.Expr] = {}
    by_name: dict[str, list] = {}
    kernel.op_count = kernel.op_count_cse = 0
    for sl, outs in programs:
        for sym, expr in sl.temporaries:
            if sym in values:  # an assignment both parts hold (a named intermediate)
                if values[sym] != expr:  # temporaries are numbered apart: never
                    raise ValueError(f"{kernel.name}: {sym} means two things in its parts")
                continue
            values[sym] = expr
            assignments.append((sym, expr))
        for o, entries in zip(sl.kernel.outputs, sl.outputs, strict=True):
            if o.name in outs:
                by_name[o.name] = list(entries)
        kernel.op_count += sl.kernel.op_count
        kernel.op_count_cse += sl.kernel.op_count_cse
    outputs = [by_name[o.name] for o in kernel.outputs]
    return StraightLine(kernel, assignments, outputs, _local_names(kernel, assignments))


def _cse(exprs: list, symbols) -> tuple[list, list]:
    """SymPy's CSE (repeated subtrees, then common argument subsets of sums and products),
    temporaries in traversal order."""
    return sp.cse(exprs, symbols=symbols, order="none")


def _live(assignments: list[tuple[sp.Symbol, sp.Expr]], outputs: list) -> list:
    """The assignments the outputs need, directly or through others (in their order):
    named intermediates that no output uses (a reaction of the first segment's parent, …)
    are left out, so that no target declares a variable it never reads."""
    needed: set[sp.Symbol] = set()
    for e in outputs:
        needed |= sp.sympify(e).free_symbols
    kept = []
    for sym, expr in reversed(assignments):
        if sym in needed:
            kept.append((sym, expr))
            needed |= expr.free_symbols
    return kept[::-1]


def _topological(assignments: list[tuple[sp.Symbol, sp.Expr]]):
    """Order assignments so that each follows those it uses (stable; Kahn's algorithm)."""
    import heapq

    index = {s: i for i, (s, _) in enumerate(assignments)}
    deps = [{index[f] for f in e.free_symbols if f in index} for _, e in assignments]
    users: list[list[int]] = [[] for _ in assignments]
    for i, d in enumerate(deps):
        for j in d:
            users[j].append(i)
    missing = [len(d) for d in deps]
    ready = [i for i, m in enumerate(missing) if m == 0]
    heapq.heapify(ready)
    order = []
    while ready:
        i = heapq.heappop(ready)
        order.append(assignments[i])
        for u in users[i]:
            missing[u] -= 1
            if missing[u] == 0:
                heapq.heappush(ready, u)
    if len(order) != len(assignments):
        raise ValueError("cyclic assignments")
    return order


def used_locals(sl: StraightLine) -> dict[str, list[tuple[int, str]]]:
    """Per argument vector, the (index, local name) pairs the code actually uses."""
    free: set[sp.Symbol] = set()
    for _, e in sl.temporaries:
        free |= e.free_symbols
    for out in sl.outputs:
        for e in out:
            free |= sp.sympify(e).free_symbols
    used: dict[str, list[tuple[int, str]]] = {}
    for vec, syms in sl.kernel.args.items():
        used[vec] = [(i, f"{vec}_{i}") for i, s in enumerate(syms) if s in free]
    return used


# ---------------------------------------------------------------------------------------
# C
# ---------------------------------------------------------------------------------------
class KernelCPrinter(C99CodePrinter):
    """C99 with locals for symbols and small integer powers as products."""

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__(PRINT_SETTINGS)
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:  # noqa: N802 (SymPy's naming)
        return self._names.get(expr, expr.name)

    def _print_Pow(self, expr: sp.Pow) -> str:  # noqa: N802
        base, e = expr.base, expr.exp
        if e.is_Integer and 1 < int(e) <= 4:
            # parenthesized: SymPy prints a/b**2 as "a/" + this, so a bare b*b would be wrong
            b = self.parenthesize(base, 100)
            return "(" + "*".join([b] * int(e)) + ")"
        if e.is_Integer and -4 <= int(e) <= -1:
            b = self.parenthesize(base, 100)
            return f"(1.0/({'*'.join([b] * -int(e))}))"
        if e == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        if e == sp.Rational(-1, 2):
            return f"(1.0/sqrt({self._print(base)}))"
        return super()._print_Pow(expr)

    def _print_Float(self, expr: sp.Float) -> str:  # noqa: N802
        return repr(float(expr))

    def _print_Rational(self, expr: sp.Rational) -> str:  # noqa: N802
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Integer(self, expr: sp.Integer) -> str:  # noqa: N802
        return f"{float(expr)!r}"


def _printed(pr, memo: dict | None, sym: sp.Symbol, expr) -> str:
    """``pr.doprint(expr)``, remembered in ``memo`` by the assignment (a program two
    kernels share is printed once; the names of symbols are the same in every kernel of
    a package)."""
    if memo is None:
        return pr.doprint(expr)
    key = (sym, expr)
    text = memo.get(key)
    if text is None:
        text = memo[key] = pr.doprint(expr)
    return text


def c_body(sl: StraightLine, indent: str = "    ", memo: dict | None = None) -> list[str]:
    """Statements of a C kernel body: unpacking, temporaries, output stores."""
    pr = KernelCPrinter(sl.local_names)
    lines = []
    for vec, pairs in used_locals(sl).items():
        if not pairs:  # an input this kernel does not read (-Wunused-parameter)
            lines.append(f"{indent}(void){vec};")
        for i, name in pairs:
            lines.append(f"{indent}const double {name} = {vec}[{i}];")
    for t, e in sl.temporaries:
        lines.append(f"{indent}const double {t.name} = {_printed(pr, memo, t, e)};")
    for out, entries in zip(sl.kernel.outputs, sl.outputs, strict=True):
        entries = [sp.sympify(e) for e in entries]
        zeros = sum(1 for e in entries if e == 0)
        if zeros:  # one loop, not a store per zero (thousands in a sparse B: slow to compile)
            lines.append(f"{indent}for (int k = 0; k < {len(entries)}; ++k) {out.name}[k] = 0.0;")
        for k, e in enumerate(entries):
            if e != 0:
                lines.append(f"{indent}{out.name}[{k}] = {pr.doprint(e)};")
    return lines


# ---------------------------------------------------------------------------------------
# NumPy
# ---------------------------------------------------------------------------------------
class KernelNumPyPrinter(NumPyPrinter):
    """NumPy expressions over frame-vectorized locals."""

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__({"fully_qualified_modules": True, **PRINT_SETTINGS})
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:  # noqa: N802
        return self._names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:  # noqa: N802
        return repr(float(expr))


def _python_body(
    sl: StraightLine, pr, unpack: str, zeros: str, store: str, indent: str,
    memo: dict | None = None,
) -> list[str]:
    """Python statements shared by the NumPy and CasADi targets: ``unpack`` formats an
    argument entry ({vec}, {i}), ``zeros`` an output allocation ({r}, {c}) and ``store``
    an output entry ({i}, {j})."""
    lines = []
    for vec, pairs in used_locals(sl).items():
        for i, name in pairs:
            lines.append(f"{indent}{name} = {unpack.format(vec=vec, i=i)}")
    for t, e in sl.temporaries:
        lines.append(f"{indent}{t.name} = {_printed(pr, memo, t, e)}")
    for out, entries in zip(sl.kernel.outputs, sl.outputs, strict=True):
        r, c = out.shape
        lines.append(f"{indent}{out.name} = {zeros.format(r=r, c=c)}")
        for k, e in enumerate(entries):
            e = sp.sympify(e)
            if e == 0:
                continue
            lines.append(f"{indent}{out.name}{store.format(i=k // c, j=k % c)} = {pr.doprint(e)}")
    return lines


def numpy_body(sl: StraightLine, indent: str = "    ", memo: dict | None = None) -> list[str]:
    """Statements of a vectorized NumPy kernel: inputs are (N, k) arrays."""
    pr = KernelNumPyPrinter(sl.local_names)
    return _python_body(
        sl, pr, "{vec}[:, {i}]", "numpy.zeros((n, {r}, {c}))", "[:, {i}, {j}]", indent, memo
    )


# ---------------------------------------------------------------------------------------
# CasADi
# ---------------------------------------------------------------------------------------
class KernelCasadiPrinter(PythonCodePrinter):
    """Python expressions over CasADi SX locals."""

    _kf = {
        "sin": "ca.sin",
        "cos": "ca.cos",
        "tan": "ca.tan",
        "atan2": "ca.atan2",
        "sqrt": "ca.sqrt",
        "exp": "ca.exp",
        "log": "ca.log",
        "Abs": "ca.fabs",
    }

    def __init__(self, names: dict[sp.Symbol, str]) -> None:
        super().__init__(PRINT_SETTINGS)
        self._names = names

    def _print_Symbol(self, expr: sp.Symbol) -> str:  # noqa: N802
        return self._names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:  # noqa: N802
        return repr(float(expr))

    def _print_Function(self, expr) -> str:  # noqa: N802
        name = type(expr).__name__
        if name in self._kf:
            return f"{self._kf[name]}({', '.join(self._print(a) for a in expr.args)})"
        return super()._print_Function(expr)

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:  # noqa: N802
        if expr.exp == sp.Rational(1, 2):
            return f"ca.sqrt({self._print(expr.base)})"
        if expr.exp == sp.Rational(-1, 2):
            return f"(1/ca.sqrt({self._print(expr.base)}))"
        return f"{self.parenthesize(expr.base, 100)}**{self.parenthesize(expr.exp, 100)}"

    def _print_Pi(self, expr) -> str:  # noqa: N802
        return "math.pi"

    def _print_Piecewise(self, expr) -> str:  # noqa: N802
        """Nested ``ca.if_else`` (Python's conditional expression cannot take SX)."""
        *pieces, (last, cond) = expr.args
        if cond is not sp.true:
            raise ValueError("a Piecewise for CasADi needs a final (value, True) piece")
        out = self._print(last)
        for value, c in reversed(pieces):
            out = f"ca.if_else({self._print(c)}, {self._print(value)}, {out})"
        return out

    def _print_And(self, expr) -> str:  # noqa: N802
        """``ca.logic_and`` (Python's ``and`` asks an SX for its truth value)."""
        out = self._print(expr.args[0])
        for a in expr.args[1:]:
            out = f"ca.logic_and({out}, {self._print(a)})"
        return out

    def _print_Or(self, expr) -> str:  # noqa: N802
        out = self._print(expr.args[0])
        for a in expr.args[1:]:
            out = f"ca.logic_or({out}, {self._print(a)})"
        return out

    def _print_Not(self, expr) -> str:  # noqa: N802
        return f"ca.logic_not({self._print(expr.args[0])})"

    def _print_Abs(self, expr) -> str:  # noqa: N802
        return f"ca.fabs({self._print(expr.args[0])})"

    def _print_atan2(self, expr) -> str:
        return f"ca.atan2({self._print(expr.args[0])}, {self._print(expr.args[1])})"

    def _print_sin(self, expr) -> str:
        return f"ca.sin({self._print(expr.args[0])})"

    def _print_cos(self, expr) -> str:
        return f"ca.cos({self._print(expr.args[0])})"


def casadi_body(sl: StraightLine, indent: str = "    ", memo: dict | None = None) -> list[str]:
    """Statements building SX outputs from SX argument vectors."""
    pr = KernelCasadiPrinter(sl.local_names)
    return _python_body(sl, pr, "{vec}[{i}]", "ca.SX.zeros({r}, {c})", "[{i}, {j}]", indent,
                        memo)
