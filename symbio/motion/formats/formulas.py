"""Motions given as formulas of time (``.toml``): angles with exact velocities and
accelerations.

A motion file of the form::

    [motion]
    description = "elbow flexion, raised cosine"   # optional
    duration = 1.79          # s: frames from t = start to start + duration
    rate = 200               # Hz
    start = 0.0              # s (optional)
    in_degrees = true        # the formulas give degrees (false: radians)

    [motion.angles]          # one formula of t per angle, named as in angle files
    S = "30 * (1 - cos(2*pi*t/1.79)) / 2"
    E = "10 + 110 * (1 - cos(2*pi*t/1.79)) / 2"

gives each angle, its velocity and its acceleration at the frames, the derivatives exact
(differentiated by SymPy), so that the motion is used as it is, with no smoothing (the
exact-rate path of the angle files, :mod:`symbio.motion.formats.angles`). A formula is
data, never code: it is parsed into a SymPy expression node by node from a small grammar —
numbers, ``t``, ``pi``, ``+ - * / **``, parentheses and the functions of
:data:`FUNCTIONS` — and nothing is evaluated as Python.

>>> f = formula("2*t**2 + sin(t)", key="angles.S")
>>> t = _symbol()
>>> [float(v) for v in (f.subs(t, 0.0), f.diff(t, 2).subs(t, 0.0))]
[0.0, 4.0]
"""

from __future__ import annotations

import ast
import math
import tomllib
import warnings
from collections.abc import Iterable, Mapping
from typing import Literal

import numpy as np

from symbio.model import Model
from symbio.model.inputs import InputFileError, read_input_text
from symbio.motion.data import AngleData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import MAX_FRAMES, PathLike, Table, check_frames
from symbio.motion.formats.angles import angles_from_table

__all__ = ["FUNCTIONS", "MAX_FORMULA", "MAX_FORMULA_BYTES", "formula", "read_formulas"]

#: the functions a formula may call, by name (SymPy's)
FUNCTIONS = ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp",
             "log", "sqrt")
#: the longest formula read [characters]
MAX_FORMULA = 1000
#: the deepest nesting of a formula's nodes, and of its function calls
MAX_DEPTH = 60
MAX_CALL_NESTING = 8
#: the largest motion formula file read [bytes]
MAX_FORMULA_BYTES = 1_000_000

_sp = None
#: more frames than any file may hold (a float: duration × rate may not fit an int)
MAX_FRAMES_FLOAT = float(MAX_FRAMES + 1)


def _sympy():
    global _sp
    if _sp is None:
        import sympy

        _sp = sympy
    return _sp


def _symbol():
    """The time symbol ``t`` of the formulas."""
    return _sympy().Symbol("t", real=True)


def formula(text: str, *, key: str, file: PathLike = ""):
    """The SymPy expression of a formula of ``t`` (see the module doc for the grammar),
    else a :class:`MotionError` naming ``key`` and what is wrong."""
    sp = _sympy()
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        text = repr(text)  # a constant angle
    if not isinstance(text, str):
        raise MotionError(f"{key}: expected a formula of t as a string, got {text!r}",
                          file=file)
    if len(text) > MAX_FORMULA:
        raise MotionError(f"{key}: a formula of at most {MAX_FORMULA} characters, got "
                          f"{len(text)}", file=file)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError) as exc:
        raise MotionError(f"{key}: not a formula ({getattr(exc, 'msg', exc)}): {text!r}",
                          file=file) from None
    t = _symbol()
    functions = {name: getattr(sp, name) for name in FUNCTIONS}
    # constant parts are computed in Python floats (SymPy would work out a tower of powers
    # or sin(2.0**1e6) at any size and precision): a node is a float or an expression of t
    floats = {name: getattr(math, name) for name in FUNCTIONS}
    binary = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
              ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
              ast.Pow: lambda a, b: a**b}

    def bad(what: str):
        allowed = ", ".join(FUNCTIONS)
        return MotionError(
            f"{key}: {what} in {text!r} (a formula holds numbers, t, pi, + - * / **, "
            f"parentheses and the functions {allowed})", file=file)

    def constant(how, *args) -> float:
        try:
            value = how(*args)
        except (OverflowError, ZeroDivisionError, ValueError):
            value = math.nan
        if isinstance(value, complex) or not math.isfinite(value):
            raise bad("a constant part that is not a finite real number")
        return float(value)

    def build(node: ast.AST, depth: int = 0, calls: int = 0):
        if depth > MAX_DEPTH:
            raise bad("nesting too deep")
        if isinstance(node, ast.Expression):
            return build(node.body, depth + 1, calls)
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise bad(f"{node.value!r} is not a number")
            return constant(float, node.value)
        if isinstance(node, ast.Name):
            if node.id == "t":
                return t
            if node.id == "pi":
                return math.pi
            raise bad(f"unknown name '{node.id}'")
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            value = build(node.operand, depth + 1, calls)
            return -value if isinstance(node.op, ast.USub) else value
        if isinstance(node, ast.BinOp) and type(node.op) in binary:
            left = build(node.left, depth + 1, calls)
            right = build(node.right, depth + 1, calls)
            how = binary[type(node.op)]
            if isinstance(left, float) and isinstance(right, float):
                return constant(how, left, right)
            return how(sp.Float(left) if isinstance(left, float) else left,
                       sp.Float(right) if isinstance(right, float) else right)
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in functions:
                name = node.func.id if isinstance(node.func, ast.Name) else "this call"
                raise bad(f"unknown function '{name}'")
            if node.keywords or len(node.args) != 1:
                raise bad(f"{node.func.id}() takes one argument")
            if calls >= MAX_CALL_NESTING:  # their derivatives grow as the nesting's cube
                raise bad(f"functions nested more than {MAX_CALL_NESTING} deep")
            arg = build(node.args[0], depth + 1, calls + 1)
            if isinstance(arg, float):
                return constant(floats[node.func.id], arg)
            return functions[node.func.id](arg)
        raise bad(f"'{ast.unparse(node)}' is not allowed")

    try:
        expr = build(tree)
    except RecursionError:
        raise bad("nesting too deep") from None
    expr = sp.Float(expr) if isinstance(expr, float) else expr
    if expr.has(sp.I, sp.zoo, sp.oo, sp.nan):
        raise bad("a value that is not a finite real number")
    return expr


def _values(expr, t: np.ndarray, *, key: str, file: PathLike) -> np.ndarray:
    """``expr`` at the times ``t`` (an array of floats), finite, else a MotionError."""
    sp = _sympy()
    if expr.has(sp.I, sp.zoo, sp.oo, sp.nan):
        raise MotionError(f"{key} is not a finite real number", file=file)
    fn = sp.lambdify(_symbol(), expr, modules="numpy")
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = np.asarray(fn(t))
    if np.iscomplexobj(raw):
        raise MotionError(f"{key} is not a real number at every frame", file=file)
    out = np.broadcast_to(raw.astype(float), t.shape).copy()
    bad = np.flatnonzero(~np.isfinite(out))
    if bad.size:
        k = int(bad[0])
        raise MotionError(f"{key} is not finite at t = {float(t[k])!r} s (frame {k})",
                          file=file)
    return out


def _number(section: Mapping, name: str, *, file: PathLike, positive: bool = True,
            default: float | None = None) -> float:
    value = section.get(name, default)
    key = f"motion.{name}"
    if value is None:
        raise MotionError(f"{key}: missing (expected a number)", file=file)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
            value) or (positive and value <= 0):
        raise MotionError(
            f"{key}: expected a {'positive ' if positive else ''}number, got {value!r}",
            file=file)
    return float(value)


def read_formulas(
    path: PathLike,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping | None = None,
) -> AngleData:
    """The angles of ``model`` from a motion formula file (see the module doc), with their
    exact velocities and accelerations, at ``start + k / rate`` up to ``start +
    duration``. Angle names resolve as in angle files (joints, their ``coordinates``,
    ``names``, segments with ``kind="absolute"``); ``in_degrees`` must agree with the file's
    ``in_degrees`` when both are given."""
    try:
        text = read_input_text(path, MAX_FORMULA_BYTES, "motion file")
    except InputFileError as exc:
        raise MotionError(str(exc), file=path) from None
    except FileNotFoundError:
        raise MotionError("no such file", file=path) from None
    except OSError as exc:
        raise MotionError(f"cannot read: {exc.strerror or exc}", file=path) from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MotionError(f"not a TOML file: {exc}", file=path) from None
    motion = doc.get("motion")
    if not isinstance(motion, dict) or set(doc) - {"motion"}:
        raise MotionError(
            "a motion formula file has one table, [motion] (with [motion.angles]); got "
            f"{', '.join(sorted(doc)) or 'nothing'}", file=path)
    known = {"description", "duration", "rate", "start", "in_degrees", "angles"}
    extra = sorted(set(motion) - known)
    if extra:
        raise MotionError(f"motion: unknown key(s) {', '.join(extra)} (expected "
                          f"{', '.join(sorted(known))})", file=path)
    duration = _number(motion, "duration", file=path)
    rate = _number(motion, "rate", file=path)
    start = _number(motion, "start", file=path, positive=False, default=0.0)
    count = duration * rate * (1 + 1e-12)
    if not count < MAX_FRAMES_FLOAT:
        raise MotionError(f"motion: duration × rate gives {count:.3g} frames: at most "
                          f"{MAX_FRAMES} frames are read", file=path)
    n = int(math.floor(count)) + 1
    check_frames(n, file=path)
    if n < 2:
        raise MotionError("motion: duration × rate gives fewer than two frames", file=path)
    deg = motion.get("in_degrees")
    if not isinstance(deg, bool):
        raise MotionError(f"motion.in_degrees: expected true or false, got {deg!r}"
                          if deg is not None else
                          "motion.in_degrees: missing (true: the formulas give degrees; "
                          "false: radians)", file=path)
    angles = motion.get("angles")
    if not isinstance(angles, dict) or not angles:
        raise MotionError("motion.angles: expected a table of formulas, one per angle",
                          file=path)
    t = start + np.arange(n) / rate
    if not np.all(np.isfinite(t)):
        raise MotionError("motion.start: the times are not finite", file=path)
    # the names first, on two frames of zeros: an unknown name is an error before anything
    # is computed at every frame
    zeros = {c: np.zeros(2) for name in angles for c in (name, f"{name}_d", f"{name}_dd")}
    angles_from_table(Table(str(path), np.array([0.0, 1.0]), zeros,
                            meta={"inDegrees": "yes" if deg else "no"},
                            header_line=None), model,
                      in_degrees=in_degrees, kind=kind, ignore=ignore, names=names)
    sp = _sympy()
    columns: dict[str, np.ndarray] = {}
    for name, text_ in angles.items():
        key = f"motion.angles.{name}"
        expr = formula(text_, key=key, file=path)
        columns[name] = _values(expr, t, key=key, file=path)
        columns[f"{name}_d"] = _values(sp.diff(expr, _symbol()), t, key=f"{key} (velocity)",
                                       file=path)
        columns[f"{name}_dd"] = _values(sp.diff(expr, _symbol(), 2), t,
                                        key=f"{key} (acceleration)", file=path)
    tab = Table(str(path), t, columns, meta={"inDegrees": "yes" if deg else "no"},
                meta_lines={}, name=str(motion.get("description", "")), header_line=None)
    data = angles_from_table(tab, model, in_degrees=in_degrees, kind=kind, ignore=ignore,
                             names=names)
    formulas = "; ".join(f"{k} = {v}" for k, v in angles.items())
    data.notes = "; ".join(p for p in (
        data.notes, f"given as formulas of t ({'degrees' if deg else 'radians'}): "
        f"{formulas}; velocities and accelerations differentiated exactly (SymPy)") if p)
    return data
