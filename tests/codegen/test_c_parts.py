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
