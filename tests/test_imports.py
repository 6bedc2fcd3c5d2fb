"""``symbio solve`` imports what it uses only (issue 13): with compiled kernels, solving the
muscle forces of a motion at the default cost (stress, p = 2) loads neither SymPy nor the
code generator, scipy (scipy.signal: only the optional low-pass needs it; the splines are
NumPy's), pint (the plain quantities of a model file convert without it), CasADi (the
batched active-set method solves the QPs), matplotlib nor opensim. A structural test: it
reads ``sys.modules`` of a fresh interpreter after the command, and times nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from symbio.codegen import compile_model
from symbio.model import load_model
from symbio.motion import synthetic_trajectory
from symbio.motion.io import write_sto

#: modules ``symbio solve`` (default cost, compiled kernels) must not load
NOT_IMPORTED = (
    "sympy",
    "scipy",  # scipy.signal (the optional low-pass), scipy.interpolate (NumPy splines)
    "pint",
    "casadi",
    "matplotlib",
    "opensim",
    "jinja2",
    "symbio.codegen.emit",
    "symbio.codegen.printers",
    "symbio.studies",
    "symbio.opensim",
)

_PROBE = """
import json, sys
from symbio.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "modules": sorted(sys.modules)}))
"""


@pytest.fixture(scope="module")
def kernels(tmp_path_factory) -> Path:
    """The upper limb's kernels (absolute angles, the default set), compiled once."""
    out = tmp_path_factory.mktemp("kernels") / "upper_limb"
    compile_model(load_model("upper_limb"), out, coords=("absolute_angles",))
    return out


@pytest.fixture(scope="module")
def motion(tmp_path_factory) -> Path:
    """A 359-frame .mot of the upper limb's synthetic task (joint angles in degrees)."""
    traj = synthetic_trajectory(load_model("upper_limb"), frames=359)
    path = tmp_path_factory.mktemp("motion") / "motion.mot"
    columns = {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)}
    return write_sto(path, traj.t, columns, in_degrees=True)


def _modules_after(args: list[str], cwd: Path) -> set[str]:
    """The modules loaded by ``symbio <args>`` in a fresh interpreter (its exit status 0)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONSTARTUP"}
    proc = subprocess.run(
        [sys.executable, "-c", _PROBE, *args],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout.strip().splitlines()[-1])
    assert report["rc"] == 0, proc.stdout + proc.stderr
    return set(report["modules"])


def _loaded(modules: set[str], name: str) -> bool:
    return name in modules or any(m.startswith(name + ".") for m in modules)


@pytest.mark.parametrize("which,cost", [("mot", []), ("synthetic", []),
                                        ("mot", ["--p", "1"]), ("mot", ["--p", "3"]),
                                        ("mot", ["--cost", "minmax"])])
def test_solve_imports_only_what_it_uses(which, cost, kernels, motion, tmp_path):
    """Every cost: the LPs by the C simplex, p = 2 by the C active set, other p by Newton
    steps of it — no CasADi, no SciPy."""
    source = str(motion) if which == "mot" else "synthetic"
    modules = _modules_after(
        ["solve", "upper_limb", "--motion", source, "--kernels", str(kernels),
         "-o", str(tmp_path / "forces.csv"), "-q", *cost],
        tmp_path,
    )
    loaded = [name for name in NOT_IMPORTED if _loaded(modules, name)]
    assert not loaded, f"symbio solve imported {loaded}"
    assert (tmp_path / "forces.csv").is_file()


def test_the_probe_sees_imports(tmp_path):
    """The same probe does see what a command loads: ``symbio equations`` derives with
    SymPy (so the test above can fail)."""
    modules = _modules_after(["equations", "upper_limb", "--coords", "absolute_angles"], tmp_path)
    assert _loaded(modules, "sympy") and _loaded(modules, "pint") is False


def test_importing_the_cli_loads_no_dependency_of_a_command():
    """``import symbio.cli`` (every command's parser) loads none of the heavy dependencies."""
    code = (
        "import json, sys; import symbio.cli; "
        "print(json.dumps(sorted(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    modules = set(json.loads(out))
    heavy = ("sympy", "scipy", "pint", "casadi", "matplotlib", "opensim", "jinja2")
    assert not [m for m in heavy if _loaded(modules, m)]


def test_the_cli_error_classes_resolve():
    """``symbio.cli`` names the error classes of other stages by module and name (so that a
    command imports only the stages it uses): each names an exception class there."""
    import importlib

    from symbio.cli import USER_ERRORS

    for module, name in USER_ERRORS:
        cls = getattr(importlib.import_module(module), name)
        assert isinstance(cls, type) and issubclass(cls, Exception), (module, name)
