"""symbio's own C libraries: built into this user's cache, loaded only as built."""

import ctypes
import os
import shutil

import pytest

from symbio.kernels import native

pytestmark = pytest.mark.skipif(not any(shutil.which(c) for c in ("cc", "gcc", "clang")),
                                reason="no C compiler")

SOURCE = "double symbio_test_twice(double x) { return 2.0 * x; }\n"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMBIO_CACHE", str(tmp_path / "cache"))
    src = tmp_path / "twice.c"
    src.write_text(SOURCE)
    return src


def _twice(lib: ctypes.CDLL, x: float) -> float:
    fn = lib.symbio_test_twice
    fn.argtypes, fn.restype = [ctypes.c_double], ctypes.c_double
    return fn(x)


def test_built_once_into_the_cache_then_reused(cache, tmp_path):
    lib = native.build_library(cache, "twice")
    assert lib.is_relative_to(tmp_path / "cache" / "libs")
    assert lib.with_name(lib.name + ".sha256").exists()
    assert _twice(native.load_library(cache, "twice"), 1.5) == 3.0
    mtime = lib.stat().st_mtime_ns
    assert native.build_library(cache, "twice") == lib and lib.stat().st_mtime_ns == mtime
    assert not [p for p in lib.parent.iterdir() if p.name.endswith(".tmp")]


def test_a_changed_source_is_another_library(cache):
    first = native.build_library(cache, "twice")
    cache.write_text(SOURCE.replace("2.0", "3.0"))
    second = native.build_library(cache, "twice")
    assert second != first
    assert _twice(native.load_library(cache, "twice"), 1.0) == 3.0


def test_a_tampered_library_is_rebuilt_not_loaded(cache):
    lib = native.build_library(cache, "twice")
    good = lib.read_bytes()
    lib.write_bytes(good[:-16] + b"\0" * 16)  # not what this user built
    assert not native._trusted(lib)
    again = native.build_library(cache, "twice")
    assert again == lib and native._trusted(lib)
    assert _twice(native.load_library(cache, "twice"), 2.0) == 4.0


def test_a_failed_compile_is_a_clear_error(cache):
    cache.write_text("this is not C\n")
    with pytest.raises(native.NativeBuildError, match="failed"):
        native.build_library(cache, "broken")


def test_another_users_cache_is_refused(cache, tmp_path, monkeypatch):
    bad = tmp_path / "shared"
    bad.mkdir()
    os.chmod(bad, 0o777)
    monkeypatch.setenv("SYMBIO_CACHE", str(bad))
    with pytest.raises(native.NativeBuildError, match="writable by others"):
        native.build_library(cache, "twice")


def test_a_missing_source_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMBIO_CACHE", str(tmp_path / "cache"))
    with pytest.raises(native.NativeBuildError, match="cannot read"):
        native.build_library(tmp_path / "absent.c", "absent")


def test_the_solver_sources_ship_with_the_package():
    """The C sources the solvers build from are package data (pyproject's package-data)."""
    from importlib.resources import files

    backends = files("symbio.optimize.backends")
    for name in ("active_set.c", "simplex.c", "dense.h"):
        assert backends.joinpath(name).is_file(), name


def test_a_changed_header_is_another_library(tmp_path, monkeypatch):
    """The headers a source includes are part of its library's name: editing one builds
    anew (a stale library would otherwise be reused)."""
    monkeypatch.setenv("SYMBIO_CACHE", str(tmp_path / "cache"))
    (tmp_path / "k.h").write_text("#define K 2.0\n")
    src = tmp_path / "k.c"
    src.write_text('#include "k.h"\ndouble symbio_test_twice(double x) { return K * x; }\n')
    first = native.build_library(src, "k", includes=[tmp_path / "k.h"])
    assert _twice(native.load_library(src, "k", includes=[tmp_path / "k.h"]), 1.0) == 2.0
    (tmp_path / "k.h").write_text("#define K 3.0\n")
    second = native.build_library(src, "k", includes=[tmp_path / "k.h"])
    assert second != first
    assert _twice(native.load_library(src, "k", includes=[tmp_path / "k.h"]), 1.0) == 3.0
