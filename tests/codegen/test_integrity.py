"""A generated package records the sha256 of each of its files in its manifest, and a
file that does not match is never built, imported or loaded (issue 11): the kernel store
names it ("modified or half-written: <file>") and the package's own ``load()`` raises
``PackageModifiedError`` — a clear error, never a crash and never the edited code run."""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

from symbio.codegen import compile_model
from symbio.kernels import import_package
from symbio.kernels.store import KernelsError, find_package, package_problem
from symbio.model import load_model

REPO = Path(__file__).resolve().parents[2]
COMMITTED = ["upper_limb", "upper_limb_oi", "upper_limb_m4split"]
SETS = ("absolute_angles",)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def package(tmp_path):
    model = load_model("upper_limb")
    out = tmp_path / "ul"
    compile_model(model, out, coords=["joint"], targets=["c", "python", "casadi"],
                  build_c=False)
    return model, out


@pytest.mark.parametrize("name", COMMITTED)
def test_the_manifest_records_every_file(name):
    """The committed packages (reproduced byte for byte by test_emission) hold the hash of
    each of their files."""
    pkg = REPO / "generated" / name
    files = json.loads((pkg / "manifest.json").read_text(encoding="utf-8"))["files"]
    on_disk = sorted(p.name for p in pkg.iterdir() if p.is_file() and p.name != "manifest.json")
    assert sorted(files) == on_disk
    for f, digest in files.items():
        assert _sha(pkg / f) == digest, f


def test_an_intact_package_serves(package):
    model, out = package
    assert package_problem(out, model, SETS) is None
    pkg = import_package(out, fresh=True)
    assert pkg.load("numpy").backend == "numpy" and pkg.load("c").backend == "c"


EDITS = {
    "kernels.c": lambda t: t + "\n__attribute__((constructor)) static void f(void) {}\n",
    "kernels.h": lambda t: t.replace("#define", "#define X 1\n#define", 1),
    "numpy_kernels.py": lambda t: t[: len(t) // 2],  # half-written
    "_c.py": lambda t: t + "\nraise SystemExit(3)\n",
    "casadi_kernels.py": lambda t: "raise SystemExit(3)\n" + t,
    "__init__.py": lambda t: t + "\n# edited\n",
}


@pytest.mark.parametrize("name", list(EDITS))
def test_the_store_names_a_modified_file(package, name):
    model, out = package
    path = out / name
    path.write_text(EDITS[name](path.read_text(encoding="utf-8")), encoding="utf-8")
    assert package_problem(out, model, SETS) == f"modified or half-written: {name}"
    with pytest.raises(KernelsError, match=f"modified or half-written: {name}"):
        find_package(model, SETS, kernels_dir=out)
    path.unlink()
    assert "missing" in package_problem(out, model, SETS)


@pytest.mark.parametrize("name", ["kernels.c", "kernels.h", "_c.py"])
def test_load_refuses_modified_c_sources(package, name):
    model, out = package
    pkg = import_package(out, fresh=True)
    path = out / name
    path.write_text(EDITS[name](path.read_text(encoding="utf-8")), encoding="utf-8")
    for backend in ("c", "auto"):  # no silent fallback: the package is damaged
        with pytest.raises(pkg.PackageModifiedError, match=f"{name}: modified or half-written"):
            pkg.load(backend)
    assert not (out / "_build").exists()  # nothing was compiled
    assert pkg.load("numpy").backend == "numpy"  # the intact part still serves


def test_the_c_loader_builds_only_recorded_sources(package):
    """_c.build (used by compile and by load) checks kernels.c against the manifest."""
    import importlib.util

    _, out = package
    spec = importlib.util.spec_from_file_location("_c_probe", out / "_c.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (out / "kernels.c").write_text("int x;\n", encoding="utf-8")
    with pytest.raises(mod.PackageModifiedError, match="kernels.c: modified or half-written"):
        mod.build(out, "upper_limb")


def test_import_refuses_a_modified_numpy_kernels_file(package, tmp_path):
    """The NumPy kernels are imported on first use (the C path never compiles them): the
    check then refuses the edited file before it runs."""
    _, out = package
    marker = tmp_path / "MARKER"
    path = out / "numpy_kernels.py"
    path.write_text(f"open({str(marker)!r}, 'w')\n" + path.read_text(encoding="utf-8"))
    probe = (
        "import sys; sys.path.insert(0, sys.argv[1])\n"
        "import ul\n"
        "try:\n    getattr(ul.load('numpy'), ul.FUNCTIONS[0])\nexcept RuntimeError as e:\n"
        "    print(type(e).__name__, e); sys.exit(7)\n"
    )
    done = subprocess.run([sys.executable, "-c", probe, str(out.parent)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 7, done.stderr
    assert "PackageModifiedError" in done.stdout and "numpy_kernels.py" in done.stdout
    assert not marker.exists(), "the edited file ran"


def test_load_refuses_modified_casadi_kernels(package):
    pytest.importorskip("casadi")
    _, out = package
    pkg = import_package(out, fresh=True)
    path = out / "casadi_kernels.py"
    path.write_text(EDITS["casadi_kernels.py"](path.read_text(encoding="utf-8")))
    with pytest.raises(pkg.PackageModifiedError, match="casadi_kernels.py"):
        pkg.load("casadi")
    from symbio.kernels.store import casadi_functions

    funcs = casadi_functions(pkg)
    with pytest.raises(pkg.PackageModifiedError, match="casadi_kernels.py"):
        funcs["absolute_angles_static_terms"]


def test_solve_with_a_modified_package_exits_2(package, tmp_path):
    _, out = package
    (out / "kernels.c").write_text("garbage", encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "symbio.cli", "solve", "upper_limb", "--kernels", str(out),
         "-o", str(tmp_path / "r.csv")],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )
    assert done.returncode == 2, done.stderr
    assert "modified or half-written: kernels.c" in done.stderr
    assert "Traceback" not in done.stderr
