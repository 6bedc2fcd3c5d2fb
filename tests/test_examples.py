"""The examples run (issue 12): the emitted C kernels inside a C and a C++ program, built
with -std=c99 / -std=c++11 -Wall -Wextra -Werror from the examples' Makefile, and their
output checked against statics worked by hand (seed 004 Table 2) and the NumPy kernels."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from symbio.kernels import import_package

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PACKAGE = ROOT / "generated" / "upper_limb"
G = 9.81
# seed 004 Table 2: arm S1 and forearm S2 (with 2.5 kg in hand)
L1, M2, XI2, ETA2 = 0.311, 5.2, 0.256, -0.005


@pytest.fixture(scope="module")
def c_example(tmp_path_factory):
    if shutil.which("make") is None or shutil.which("cc") is None or shutil.which("c++") is None:
        pytest.skip("make, cc and c++ are needed")
    work = tmp_path_factory.mktemp("c_example")
    for f in ("main.c", "Makefile"):
        shutil.copy(EXAMPLES / "c" / f, work / f)
    done = subprocess.run(["make", f"KERNELS={PACKAGE}"], cwd=work, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr  # -Werror: no warning either
    return work


def _run(program: Path) -> dict[str, np.ndarray]:
    done = subprocess.run([str(program)], capture_output=True, text=True, check=True)
    out = {}
    for line in done.stdout.splitlines():
        label, what, *values = line.split()
        out[f"{label} {what}"] = np.array([float(v) for v in values])
    return out


def test_the_c_program_gives_the_statics_of_the_arm(c_example):
    out = _run(c_example / "static_terms")
    phi1, phi2 = 0.3, 1.2
    # at rest, tau = -f_g = dV/dphi; the forearm's row carries its own weight only
    forearm = M2 * G * (XI2 * math.sin(phi2) + ETA2 * math.cos(phi2))
    assert out["default tau"][1] == pytest.approx(forearm, rel=1e-12)
    # doubling the forearm's mass (a runtime parameter) doubles that row and adds its
    # weight at the elbow, Δm g l1 sin phi1, to the arm's row
    assert out["heavy tau"][1] == pytest.approx(2 * forearm, rel=1e-12)
    assert out["heavy tau"][0] - out["default tau"][0] == pytest.approx(
        M2 * G * L1 * math.sin(phi1), rel=1e-12)
    np.testing.assert_array_equal(out["heavy B"], out["default B"])  # B does not see mass


def test_the_c_program_equals_the_numpy_kernels(c_example):
    out = _run(c_example / "static_terms")
    kern = import_package(PACKAGE, fresh=True).load("numpy")
    zero = np.zeros(2)
    tau, B = kern.absolute_angles_static_terms(np.array([0.3, 1.2]), zero, zero, np.zeros(6))
    np.testing.assert_allclose(out["default tau"], np.ravel(tau), rtol=1e-13)
    np.testing.assert_allclose(out["default B"], np.ravel(B), rtol=1e-12, atol=1e-18)


def test_the_cpp_program_links_the_c_kernels(c_example):
    """kernels.h declares the kernels extern "C": a C++ program links the C object."""
    assert (c_example / "static_terms_cpp").read_bytes()  # built and linked
    cpp = subprocess.run([str(c_example / "static_terms_cpp")], capture_output=True, text=True)
    c = subprocess.run([str(c_example / "static_terms")], capture_output=True, text=True)
    assert cpp.returncode == 0 and cpp.stdout == c.stdout


def test_every_committed_package_compiles_strictly(tmp_path):
    """-std=c99 -Wall -Wextra -Werror -pedantic on every committed package (M_PI, unused
    inputs and intermediates were the warnings), and kernels.h as C++."""
    if shutil.which("cc") is None or shutil.which("c++") is None:
        pytest.skip("cc and c++ are needed")
    for pkg in sorted((ROOT / "generated").iterdir()):
        if not (pkg / "kernels.c").is_file():
            continue
        c = subprocess.run(
            ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
             str(pkg / "kernels.c"), "-o", str(tmp_path / f"{pkg.name}.o")],
            capture_output=True, text=True,
        )
        assert c.returncode == 0, f"{pkg.name}: {c.stderr[-2000:]}"
        cxx = subprocess.run(
            ["c++", "-x", "c++", "-std=c++11", "-Wall", "-Wextra", "-Werror",
             "-fsyntax-only", str(pkg / "kernels.h")],
            capture_output=True, text=True,
        )
        assert cxx.returncode == 0, f"{pkg.name}: {cxx.stderr[-2000:]}"


def test_the_header_documents_each_arguments_order():
    text = (PACKAGE / "kernels.h").read_text(encoding="utf-8")
    block = text[: text.index("void upper_limb_absolute_angles_static_terms(")]
    doc = block[block.rindex("/*"):]
    assert "q[2]: phi_S1, phi_S2" in doc and "qdd[2]: phi_S1_dd, phi_S2_dd" in doc
    assert "s[6]: xS, yS, xS_d, yS_d, xS_dd, yS_dd" in doc
    assert "out tau[2]: 2 x 1" in doc and "out B[16]: 2 x 8, row-major" in doc
    assert 'extern "C"' in text and "upper_limb_default_params[UPPER_LIMB_NP]" in text


def _python_example(name: str) -> str:
    import sys

    done = subprocess.run([sys.executable, str(EXAMPLES / "python" / name)],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_the_sensitivity_sweep_example():
    """Five masses of the forearm, no recompiling: the nominal one reproduces symbio
    solve's peak forces, and a heavier forearm needs more of the elbow-crossing m4."""
    from symbio.model import load_model
    from symbio.solve import solve_motion

    lines = _python_example("sensitivity_sweep.py").strip().splitlines()
    assert len(lines) == 5
    masses = [float(s.split()[1]) for s in lines]
    m4 = [float(s.split()[5]) for s in lines]
    assert masses == pytest.approx([0.8 * M2, 0.9 * M2, M2, 1.1 * M2, 1.2 * M2], abs=5e-3)
    assert all(a < b for a, b in zip(m4, m4[1:], strict=False))
    ref = solve_motion(load_model("upper_limb"), "synthetic")
    assert m4[2] == pytest.approx(float(np.nanmax(ref.force[:, 3])), abs=1e-3)


def test_the_casadi_example_finds_symbio_s_optimum():
    from symbio.model import load_model
    from symbio.solve import solve_motion

    line = _python_example("casadi_static_optimization.py").strip().splitlines()[-1]
    sigma = np.array([float(v) for v in line.split(":")[1].split()])
    ref = solve_motion(load_model("upper_limb"), "synthetic")
    np.testing.assert_allclose(sigma, ref.sigma[100], rtol=0, atol=1e-6 * 0.75e6)
