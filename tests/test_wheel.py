"""From a built wheel, outside the checkout: a three-segment planar leg with eight muscles
(points paths with via points, effective paths with constant and polynomial moment arms,
three biarticular muscles) — written from README.md alone (tests/data/leg.toml and its
origin–insertion variant leg_oi.toml) — goes through ``check``, ``compile``, ``solve`` with
several costs, every ``study`` and ``export-osim``; ``symbio reproduce`` runs on the bundled
model. The package comes from the wheel: its templates and bundled models are package data.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel built from this checkout, installed into a folder of its own; a working
    folder outside the checkout with the leg model files."""
    base = tmp_path_factory.mktemp("wheel")
    pip = [sys.executable, "-m", "pip", "-q"]
    subprocess.run([*pip, "wheel", str(ROOT), "--no-deps", "-w", str(base / "dist")], check=True)
    wheel = next((base / "dist").glob("symbio-*.whl"))
    site = base / "site"
    subprocess.run([*pip, "install", "--no-deps", "--target", str(site), str(wheel)], check=True)
    work = base / "work"
    work.mkdir()
    for name in ("leg.toml", "leg_oi.toml"):
        shutil.copy(DATA / name, work / name)
    env = dict(os.environ, PYTHONPATH=str(site), SYMBIO_CACHE=str(base / "cache"))
    return env, work, site


def symbio(installed, *args: str, ok: bool = True) -> subprocess.CompletedProcess[str]:
    env, work, _ = installed
    done = subprocess.run(
        [sys.executable, "-P", "-m", "symbio.cli", *args],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    if ok:
        assert done.returncode == 0, f"symbio {' '.join(args)}:\n{done.stdout}\n{done.stderr}"
    assert "Traceback" not in done.stderr, done.stderr
    return done


def test_the_package_comes_from_the_wheel(installed):
    env, work, site = installed
    done = subprocess.run(
        [sys.executable, "-P", "-c", "import symbio; print(symbio.__file__)"],
        cwd=work, env=env, capture_output=True, text=True, check=True,
    )
    assert Path(done.stdout.strip()).is_relative_to(site)
    assert not (site / "symbio" / "models").is_relative_to(ROOT)
    assert (site / "symbio" / "models" / "upper_limb.toml").is_file()
    assert (site / "symbio" / "codegen" / "templates" / "kernels.c.j2").is_file()
    for name in ("active_set.c", "simplex.c", "dense.h"):  # the C solvers' sources ship
        assert (site / "symbio" / "optimize" / "backends" / name).is_file(), name
    # and they build from the wheel (without them the NumPy / HiGHS fallbacks would hide it)
    check = ("from symbio.optimize.backends import c_active_set as a\n"
             "import importlib; s = importlib.import_module('symbio.optimize.backends.c_simplex')\n"
             "assert a.unavailable() is None and s.unavailable() is None, "
             "(a.unavailable(), s.unavailable())\n")
    subprocess.run([sys.executable, "-P", "-c", check], cwd=work, env=env, check=True)


def test_leg_check_compile_solve(installed):
    _, work, _ = installed
    for f in ("leg.toml", "leg_oi.toml"):
        assert "is a valid model" in symbio(installed, "check", f).stdout
    out = symbio(installed, "compile", "leg.toml", "-o", "kernels", "-v").stdout
    assert "ops after CSE" in out
    assert (work / "kernels" / "manifest.json").is_file()
    runs = [("stress", "2"), ("minmax", "1"), ("stress", "3")]
    for cost, p in runs:
        out = f"{cost}_{p}.csv"
        done = symbio(
            installed, "solve", "leg.toml", "--kernels", "kernels", "--cost", cost, "--p", p,
            "-o", out, "-q",
        )
        assert "optimal 360, infeasible 0, failed 0" in done.stdout, done.stdout
        assert (work / out).stat().st_size > 0
    for coords in ("natural", "matrix_r"):
        done = symbio(
            installed, "solve", "leg.toml", "--kernels", "kernels", "--coords", coords, "-q"
        )
        assert "optimal 360" in done.stdout


@pytest.mark.parametrize("study", ["coordinates", "paths", "decomposition", "costs", "all"])
def test_leg_every_study(installed, study):
    _, work, _ = installed
    done = symbio(installed, "study", study, "leg.toml", "-o", f"study_{study}")
    assert "SYNTHETIC" in done.stdout
    report = (work / f"study_{study}" / "report.md").read_text(encoding="utf-8")
    assert "| §6" in report


def test_leg_montecarlo(installed):
    _, work, _ = installed
    symbio(
        installed, "study", "montecarlo", "leg.toml", "--samples", "6", "--workers", "1",
        "-o", "mc",
    )
    assert (work / "mc" / "montecarlo_samples.csv").is_file()


def test_leg_export_osim(installed):
    # OpenSim runs in the subprocess: importing it here would clash with CasADi (DESIGN.md)
    if importlib.util.find_spec("opensim") is None:
        pytest.skip("the opensim extra is not installed")
    _, work, _ = installed
    done = symbio(installed, "export-osim", "leg.toml", "-o", "leg.osim")
    assert (work / "leg.osim").stat().st_size > 0
    assert "effective" in done.stderr  # the effective-path muscles are named as skipped


def test_reproduce_from_the_wheel(installed):
    _, work, _ = installed
    symbio(installed, "reproduce", "-o", "report")
    assert (work / "report" / "report.md").is_file()
    for task in ("flexion", "overhead", "deep_flexion"):  # one folder per synthetic task
        assert (work / "report" / task / "fig13_costs.png").is_file()
