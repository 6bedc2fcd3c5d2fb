"""Helpers shared by the model-front-end tests."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from symbio.model import ModelError, load_model

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "symbio" / "models"
UPPER = MODELS / "upper_limb.toml"
UPPER_OI = MODELS / "upper_limb_oi.toml"
UPPER_M4SPLIT = MODELS / "upper_limb_m4split.toml"


def upper_text() -> str:
    return UPPER.read_text(encoding="utf-8")


def edit(text: str, old: str, new: str) -> str:
    """``text`` with the single occurrence of ``old`` replaced (fails if it is not unique)."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def line_of(text: str, fragment: str, occurrence: int = 1) -> int:
    """1-based number of the line holding the ``occurrence``-th ``fragment``."""
    seen = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if fragment in line:
            seen += 1
            if seen == occurrence:
                return number
    raise AssertionError(f"{fragment!r} not in text")


def write(tmp_path: Path, text: str, name: str = "model.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def model_error(
    path: Path, key: str, line: int | None, *phrases: str, file: Path | None = None
) -> ModelError:
    """Load ``path``, expect a ModelError naming ``file`` (default ``path``), ``key`` and
    ``line``, with each of ``phrases`` in its message; return the error."""
    with pytest.raises(ModelError) as info:
        load_model(path)
    err = info.value
    text = str(err)
    file = path if file is None else file
    assert err.file == str(file), text
    assert err.key == key, text
    assert err.line == line, text
    where = f"{file}: {key}" if key else str(file)
    if line is not None:
        where += f" (line {line})"
    assert text.startswith(where + ": "), text
    for p in phrases:
        assert p in err.message, text
    return err


def run_check(*args: str | Path, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "symbio.cli", "check", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
    )


def assert_cli_error(path: Path, *phrases: str) -> subprocess.CompletedProcess[str]:
    """``symbio check path`` exits 2 with each phrase on stderr and no traceback."""
    r = run_check(path)
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    assert "Traceback" not in r.stdout + r.stderr
    assert r.stderr.startswith("symbio: error: "), r.stderr
    assert str(path) in r.stderr
    for p in phrases:
        assert p in r.stderr, r.stderr
    return r
