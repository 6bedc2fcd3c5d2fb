"""Emission is deterministic and reproducible; generated packages warn when their model
file changed; source text is testable without compiling (doprint-style)."""

from __future__ import annotations

import filecmp
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from symbio.codegen import compile_model, kernels_for
from symbio.codegen.printers import c_body, numpy_body, straight_line
from symbio.formulations import derive
from symbio.model import load_model
from tests.codegen._packages import import_package

REPO = Path(__file__).resolve().parents[2]
COMMITTED = ["upper_limb", "upper_limb_oi", "upper_limb_m4split"]


def _tree(path: Path) -> dict[str, bytes]:
    return {
        p.relative_to(path).as_posix(): p.read_bytes()
        for p in sorted(path.rglob("*"))
        if p.is_file() and "_build" not in p.parts and "__pycache__" not in p.parts
    }


@pytest.mark.parametrize("name", COMMITTED)
def test_committed_packages_are_reproduced_byte_for_byte(name, tmp_path):
    """`symbio compile symbio/models/<name>.toml` reproduces generated/<name>/ exactly."""
    shutil.copytree(REPO / "symbio" / "models", tmp_path / "symbio" / "models")
    model = f"symbio/models/{name}.toml"
    done = subprocess.run(
        [sys.executable, "-P", "-m", "symbio.cli", "compile", model, "-q", "--no-build"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    fresh, committed = _tree(tmp_path / "generated" / name), _tree(REPO / "generated" / name)
    assert sorted(fresh) == sorted(committed)
    for f in fresh:
        assert fresh[f] == committed[f], f"generated/{name}/{f} differs"


def test_compiling_twice_gives_identical_files(tmp_path):
    model = load_model("upper_limb")
    for d in ("a", "b"):
        compile_model(model, tmp_path / d / "pkg", coords=["joint", "natural"], build_c=False)
    cmp = filecmp.dircmp(tmp_path / "a" / "pkg", tmp_path / "b" / "pkg")
    assert not cmp.diff_files and not cmp.left_only and not cmp.right_only


def test_changed_model_file_warns_with_both_hashes(tmp_path):
    shutil.copy(REPO / "symbio" / "models" / "upper_limb.toml", tmp_path / "m.toml")
    model = load_model(tmp_path / "m.toml")
    out = tmp_path / "gen" / "m"
    compile_model(model, out, coords=["joint"], targets=["python"], build_c=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        pkg = import_package(out)  # unchanged: no warning
    recorded = pkg.MANIFEST["source_files"]["../../m.toml"]
    text = (tmp_path / "m.toml").read_text()
    (tmp_path / "m.toml").write_text(text.replace('mass = "3.2 kg"', 'mass = "3.3 kg"'))
    with pytest.warns(UserWarning, match="has changed") as rec:
        import_package(out)
    msg = str(rec[0].message)
    assert recorded[:16] in msg
    import hashlib

    now = hashlib.sha256((tmp_path / "m.toml").read_bytes()).hexdigest()
    assert now[:16] in msg


def test_manifest_lists_parameters_with_units_and_functions(tmp_path):
    model = load_model("upper_limb")
    compile_model(model, tmp_path / "p", coords=["joint"], targets=["python"], build_c=False)
    pkg = import_package(tmp_path / "p")
    m = pkg.MANIFEST
    par = {p["name"]: p for p in m["parameters"]}
    assert par["S1_m"]["unit"] == "kg" and par["S1_m"]["default"] == 3.2
    assert par["m1_A"]["unit"] == "m^2" and par["m1_A"]["key"] == "muscles.m1.pcsa"
    assert par["m4_E_c3"]["unit"] == "m/rad^3"
    assert m["model_hash"] and m["generator"].startswith("symbio")
    f = {x["name"]: x for x in m["functions"]}
    assert f["absolute_angles_static_terms"]["outputs"] == [
        {"name": "tau", "shape": [2, 1]},
        {"name": "B", "shape": [2, 8]},
    ]
    args = [a["name"] for a in f["absolute_angles_static_terms"]["args"]]
    assert args == ["q", "qd", "qdd", "s", "params"]


def test_printers_return_source_text_without_compiling():
    eq = derive(load_model("upper_limb"), "joint")
    k = next(k for k in kernels_for(eq) if k.name == "absolute_angles_mass_matrix")
    sl = straight_line(k)
    c = "\n".join(c_body(sl))
    py = "\n".join(numpy_body(sl))
    assert "M[3] =" in c and "cos(q_" in c and "pow(" not in c
    assert "numpy.cos(q_" in py and "M[:, 1, 1] =" in py


def test_baked_constants_give_the_same_numbers(tmp_path):
    model = load_model("upper_limb")
    compile_model(model, tmp_path / "free", coords=["joint"], targets=["c", "python"])
    compile_model(model, tmp_path / "baked", coords=["joint"], targets=["c", "python"], bake=True)
    a, b = import_package(tmp_path / "free").load("c"), import_package(tmp_path / "baked").load("c")
    rng = np.random.default_rng(1)
    args = (
        rng.uniform(0, 1.5, (100, 2)),
        rng.normal(size=(100, 2)),
        rng.normal(size=(100, 2)),
        rng.normal(size=(100, 6)),
    )
    free, baked = a.absolute_angles_static_terms(*args), b.absolute_angles_static_terms(*args)
    for x, y in zip(free, baked, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-13)


def test_no_compiler_falls_back_to_numpy_with_a_clear_message(tmp_path, monkeypatch):
    import tempfile

    model = load_model("upper_limb")
    out = tmp_path / "nocc"
    compile_model(model, out, coords=["joint"], targets=["c", "python"], build_c=False)
    pkg = import_package(out)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    with pytest.warns(UserWarning, match="no C compiler"):
        k = pkg.load("auto")
    assert k.backend == "numpy"
    with pytest.raises(Exception, match="no C compiler"):
        pkg.load("c")
    M = k.absolute_angles_mass_matrix(np.array([0.1, 0.2]))
    assert M.shape == (2, 2)


def test_compile_command_reports_and_rejects_bad_options(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "symbio.cli",
            "compile",
            str(REPO / "symbio/models/upper_limb.toml"),
            "-o",
            str(tmp_path / "x"),
            "--coords",
            "joint,polar",
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2 and "polar" in done.stderr and "Traceback" not in done.stderr
