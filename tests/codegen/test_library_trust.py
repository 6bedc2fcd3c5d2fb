"""A compiled kernel library is loaded only when this user built it from these sources
(issue 11): its name carries the hash of kernels.c and the flags, a ``.sha256`` record
beside it holds the hash of its bytes, and a library whose bytes do not match (truncated,
corrupt, planted without a record) is rebuilt — never loaded. When the package folder
cannot hold the library it goes to this user's cache (mode 0700), never a shared
temporary folder; a cache others may write to is refused and ``load()`` falls back to the
NumPy kernels with a warning."""

from __future__ import annotations

import hashlib
import json
import os
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from symbio.codegen import compile_model
from symbio.kernels import import_package
from symbio.model import load_model


@pytest.fixture
def package(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMBIO_CACHE", str(tmp_path / "cache"))
    model = load_model("upper_limb")
    out = tmp_path / "ul"
    compile_model(model, out, coords=["joint"], targets=["c", "python"], build_c=False)
    return out


def _reference(pkg):
    q = np.array([[0.3, 1.1], [0.5, 1.6]])
    return pkg.load("numpy").absolute_angles_mass_matrix(q)


def _library(out):
    libs = sorted((out / "_build").glob("lib*.so"))
    assert len(libs) == 1, libs
    return libs[0]


_LOAD = """
import json, sys
import numpy as np
from symbio.kernels import import_package
kern = import_package(sys.argv[1], fresh=True).load("c")
q = np.array([[0.3, 1.1], [0.5, 1.6]])
print(json.dumps([str(kern.library_path), kern.absolute_angles_mass_matrix(q).tolist()]))
"""


def _mass_matrix(out):
    """(library path, M(q) from C, M(q) from NumPy): the C library loaded in a new process,
    as a later run would (a process keeps the library it mapped first)."""
    done = subprocess.run([sys.executable, "-c", _LOAD, str(out)], capture_output=True,
                          text=True, env=os.environ.copy())
    assert done.returncode == 0, done.stderr[-3000:]
    path, got = json.loads(done.stdout.strip().splitlines()[-1])
    return Path(path), np.array(got), _reference(import_package(out, fresh=True))


def _replace(path, data):
    """Damage a file as another process would: new bytes renamed over it."""
    tmp = path.with_name(path.name + ".damage")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def test_a_built_library_records_its_hash(package):
    path, got, want = _mass_matrix(package)
    lib = _library(package)
    assert path == lib
    record = lib.with_name(lib.name + ".sha256").read_text(encoding="ascii").strip()
    assert record == hashlib.sha256(lib.read_bytes()).hexdigest()
    np.testing.assert_allclose(got, want, rtol=1e-13)


@pytest.mark.parametrize(
    "damage",
    [
        lambda b: b[: len(b) // 3],  # truncated (before: SIGBUS or "file too short")
        lambda b: b[:4096] + bytes(len(b) - 4096),  # zeroed after its header
        lambda b: b + b"\0",  # one byte more
    ],
    ids=["truncated", "zeroed", "grown"],
)
def test_a_damaged_library_is_rebuilt_not_loaded(package, damage):
    _mass_matrix(package)
    lib = _library(package)
    good = lib.read_bytes()
    _replace(lib, damage(good))
    _, got, want = _mass_matrix(package)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    rebuilt = lib.read_bytes()
    assert len(rebuilt) == len(good)  # rebuilt whole from the same sources and flags
    assert hashlib.sha256(rebuilt).hexdigest() == lib.with_name(
        lib.name + ".sha256").read_text(encoding="ascii").strip()


def test_a_library_without_its_record_is_rebuilt(package):
    """A file of the expected name that this build did not record — planted — is replaced."""
    _mass_matrix(package)
    lib = _library(package)
    lib.with_name(lib.name + ".sha256").unlink()
    _replace(lib, b"\x7fELF planted")
    _, got, want = _mass_matrix(package)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    assert lib.read_bytes()[:4] == b"\x7fELF" and lib.stat().st_size > 1000


def test_an_unusable_package_folder_builds_in_the_users_cache(package, tmp_path):
    (package / "_build").write_text("not a folder")  # the package cannot hold the library
    path, got, want = _mass_matrix(package)
    np.testing.assert_allclose(got, want, rtol=1e-13)
    cache = tmp_path / "cache"
    assert path.is_relative_to(cache)
    for d in (cache, cache / "libs"):
        assert stat.S_IMODE(d.stat().st_mode) & 0o077 == 0, oct(d.stat().st_mode)
    assert path.with_name(path.name + ".sha256").exists()


def test_a_cache_others_may_write_is_refused_with_a_numpy_fallback(package, tmp_path):
    (package / "_build").write_text("not a folder")
    cache = tmp_path / "cache"
    (cache / "libs").mkdir(parents=True)
    os.chmod(cache, 0o777)
    pkg = import_package(package, fresh=True)
    with pytest.raises(Exception, match="writable by others"):
        pkg.load("c")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        kern = pkg.load("auto")
    assert kern.backend == "numpy"
    assert any("writable by others" in str(w.message) for w in caught)
    assert not list(cache.rglob("*.so"))
