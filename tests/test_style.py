"""The code base is ruff clean (configuration in pyproject.toml)."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_clean():
    ruff = shutil.which("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (it is in the test extra)")
    done = subprocess.run([ruff, "check", "."], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


# -- the shape of the code (issue: one architecture) -----------------------------------------
import ast  # noqa: E402
import re  # noqa: E402

PACKAGE = ROOT / "symbio"

#: pipeline stages, in order: a module may import only from its own or earlier stages
STAGES = [
    ("symbio.atomic", 0),
    ("symbio.progress", 0),
    ("symbio.model", 1),
    ("symbio.geometry", 2),
    ("symbio.motion", 3),
    ("symbio.formulations", 4),
    ("symbio.codegen", 5),
    ("symbio.kernels", 6),
    ("symbio.optimize", 7),
    ("symbio.solve", 8),
    ("symbio.studies", 9),
    ("symbio.opensim", 9),
    ("symbio.cli", 10),
]


def _stage(module: str) -> int | None:
    best = None
    for prefix, stage in STAGES:
        if module == prefix or module.startswith(prefix + "."):
            best = stage
    return best


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts)
        if name.endswith(".__init__"):
            name = name[: -len(".__init__")]
        yield name, path


def test_imports_follow_the_pipeline():
    """model → geometry → motion → formulations → codegen → kernels → optimize → solve →
    studies → cli: no module imports from a later stage (lazy imports included)."""
    bad = []
    for name, path in _modules():
        own = _stage(name)
        if own is None:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = []
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                st = _stage(t)
                if t.startswith("symbio") and st is not None and st > own:
                    bad.append(f"{name} imports {t}")
    assert not bad, bad


#: string and type dispatch on coordinate sets and path types belongs to the two registries
FORBIDDEN = [
    (re.compile(r"\bcoords\s*(==|!=)\s*[\"']"), "coordinate-set string comparison"),
    (re.compile(r"\bcoords\s+(not\s+)?in\s*\("), "coordinate-set string membership"),
    (re.compile(r"isinstance\([^)]*\b(PointsPath|EffectivePath)\b"), "isinstance on path types"),
    (re.compile(r"\.type\s*(==|!=)\s*[\"'](points|effective)[\"']"), "path type string test"),
    (re.compile(r"getattr\(\s*kernels?\s*,\s*f[\"']"), "kernel lookup by formatted name"),
    (re.compile(r"matplotlib\.use\("), "matplotlib backend switched"),
]
#: the two registries, and the one place a formulation names its own kernels
REGISTRIES = {
    "symbio/model/paths",
    "symbio/formulations/__init__.py",
    "symbio/formulations/base.py",
}


def test_no_dispatch_outside_the_registries():
    bad = []
    for _, path in _modules():
        rel = path.relative_to(ROOT).as_posix()
        if any(rel.startswith(r) for r in REGISTRIES):
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for pattern, what in FORBIDDEN:
                if pattern.search(line):
                    bad.append(f"{rel}:{number}: {what}: {line.strip()}")
    assert not bad, bad
