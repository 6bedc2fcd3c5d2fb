"""A large kernels.c is compiled in parts side by side (``-DSYMBIO_PART=k``, one link):
the parts hold every kernel once, and the library gives the numbers of the NumPy kernels;
without the macro the file is still one whole translation unit."""

from __future__ import annotations

import subprocess

import numpy as np

from symbio.codegen import emit
from symbio.model.library import planar_chain
from tests.codegen._packages import compiled


def test_parts_build_and_agree(tmp_path, monkeypatch):
    monkeypatch.setattr(emit, "C_PART_OPS", 400)  # a small model in several parts
    model = planar_chain(3, muscles_per_segment=2)
    report, pkg = compiled(model, tmp_path / "pkg", coords=["joint", "natural"])
    assert report.c_error is None, report.c_error
    parts = pkg.MANIFEST["c_parts"]
    assert parts > 1
    src = (tmp_path / "pkg" / "kernels.c").read_text()
    assert src.count("#if SYMBIO_IN_PART(") == len(pkg.MANIFEST["functions"]) + 1
    c, npk = pkg.load("c"), pkg.load("numpy")
    rng = np.random.default_rng(2)
    for f in pkg.MANIFEST["functions"]:
        args = [rng.uniform(0.1, 1.0, (50, a["size"])) for a in f["args"] if a["name"] != "params"]
        with np.errstate(invalid="ignore"):  # random states: a few lengths off their range
            got, want = getattr(c, f["name"])(*args), getattr(npk, f["name"])(*args)
        got = got if isinstance(got, tuple) else (got,)
        want = want if isinstance(want, tuple) else (want,)
        for g, w in zip(got, want, strict=True):
            assert np.isfinite(w).mean() > 0.5, f["name"]
            np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-12)
    # the whole file, without the macro, is one valid translation unit as well
    done = subprocess.run(["cc", "-O0", "-fsyntax-only", str(tmp_path / "pkg" / "kernels.c")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_every_constant_the_c_printer_names_is_defined(tmp_path):
    """SymPy's C printer writes π/4, 1/π, √2, … as M_PI_4, M_1_PI, M_SQRT2 (math.h names
    that strict C99 does not define): kernels.c defines each one it may write, and a
    kernel with them compiles with -std=c99 -pedantic."""
    import math

    import sympy as sp
    from sympy.printing.c import get_math_macros

    from symbio.codegen.functions import Kernel, Output
    from symbio.codegen.printers import c_body, straight_line

    model = planar_chain(2, muscles_per_segment=1)
    compiled(model, tmp_path / "pkg", coords=["joint"], targets=["c"], build_c=False)
    src = (tmp_path / "pkg" / "kernels.c").read_text()
    for name in set(get_math_macros().values()):
        assert f"#ifndef {name}\n#define {name} " in src, name
    x = sp.Symbol("x", real=True)
    exprs = [sp.pi / 4 + x, 1 / sp.pi + x, sp.sqrt(2) + x, sp.E + x, 2 / sp.pi + x,
             sp.sqrt(2) / 2 + x]
    k = Kernel("k", "", {"q": [x]}, [Output("y", sp.Matrix(exprs))])
    body = "\n".join(c_body(straight_line(k)))
    assert "M_PI_4" in body and "M_E" in body
    begin = src.index("/* the constants")
    block = src[begin: src.index("#endif", src.index("#define M_SQRT1_2")) + len("#endif")]
    prog = tmp_path / "m.c"
    prog.write_text(
        "#include <math.h>\n#include <stdio.h>\n" + block + "\n"
        "void k(const double *q, double *y) {\n" + body + "\n}\n"
        "int main(void) {\n    double q[1] = {1.0}, y[6];\n    k(q, y);\n"
        '    printf("%.17g %.17g\\n", y[0], y[2]);\n    return 0;\n}\n')
    exe = tmp_path / "m"
    done = subprocess.run(["cc", "-std=c99", "-pedantic", "-Werror", "-o", str(exe), str(prog),
                           "-lm"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert float(out[0]) == math.pi / 4 + 1 and float(out[1]) == math.sqrt(2) + 1
