"""Kernels at runtime: one cache entry per request key, complete or absent, reused; an
explicit package must match the model; ``symbio cache list|clean``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from symbio import kernels as K
from symbio.cli import main
from symbio.kernels import cache, store
from symbio.model import load_model, set_parameter

MODEL = load_model("upper_limb")


@pytest.fixture()
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("SYMBIO_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)  # no generated/ folder here
    return tmp_path / "cache"


def test_entries_per_coordinate_set_are_reused(fresh_cache, monkeypatch):
    a = K.kernel_package(MODEL, ("absolute_angles",))
    b = K.kernel_package(MODEL, ("natural",))
    assert a is not b and a.MANIFEST["coordinate_sets"][0]["name"] == "absolute_angles"
    entries = K.entries()
    assert len(entries) == 2
    assert {e.key.coordinate_sets for e in entries} == {("absolute_angles",), ("natural",)}
    for e in entries:  # each entry has its key, its manifest and its C library
        assert json.loads((e.path / cache.KEY_FILE).read_text())["model_hash"]
        assert list((e.path / "_build").glob("*.so"))
    # no leftovers of the builds (temporary folders start with a dot)
    assert not [p for p in cache.kernels_root().iterdir() if p.name.startswith(".")]

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again")

    monkeypatch.setattr(store, "compile_into_cache", no_compile)
    for _ in range(2):  # alternating requests find their entries
        assert K.kernel_package(MODEL, ("absolute_angles",)) is a
        assert K.kernel_package(MODEL, ("natural",)) is b


def test_a_changed_model_gets_its_own_entry(fresh_cache):
    K.kernel_package(MODEL, ("joint_angles",))
    changed = set_parameter(MODEL, "segments.S1.mass", "3.3 kg")
    pkg = K.kernel_package(changed, ("joint_angles",))
    assert pkg.MANIFEST["model_hash"] != K.kernel_package(MODEL, ("joint_angles",)).MANIFEST[
        "model_hash"
    ]
    assert len(K.entries()) == 2


def test_explicit_package_must_match(fresh_cache, tmp_path):
    from symbio.codegen import compile_model

    out = tmp_path / "pkg"
    compile_model(MODEL, out, coords=["absolute_angles"], targets=["python"], build_c=False)
    assert K.find_package(MODEL, ("absolute_angles",), out) == out
    with pytest.raises(K.KernelsError, match="not natural"):
        K.find_package(MODEL, ("natural",), out)
    changed = set_parameter(MODEL, "segments.S1.mass", "3.3 kg")
    with pytest.raises(K.KernelsError, match="another version of model"):
        K.find_package(changed, ("absolute_angles",), out)
    with pytest.raises(K.KernelsError, match="no readable manifest"):
        K.find_package(MODEL, ("absolute_angles",), tmp_path)
    k = K.load_kernels(MODEL, "joint", "numpy", kernels_dir=out)  # an alias
    assert k.absolute_angles_mass_matrix(np.zeros(2)).shape == (2, 2)


def test_cache_root_is_private(fresh_cache):
    root = K.cache_root()
    assert root == fresh_cache and (root.stat().st_mode & 0o777) == 0o700


def test_cache_command_lists_and_cleans(fresh_cache, capsys):
    K.kernel_package(MODEL, ("absolute_angles",))
    assert main(["cache", "list"]) == 0
    out = capsys.readouterr().out
    assert "1 package(s)" in out and "upper_limb" in out
    assert main(["cache", "clean", "--model", "other"]) == 0
    assert len(K.entries()) == 1
    assert main(["cache", "clean"]) == 0
    assert "removed 1 package(s)" in capsys.readouterr().out
    assert K.entries() == []


def test_the_cache_key_follows_the_generators_sources(tmp_path):
    """A cached package is reused only by the code that generated it: the key holds a
    digest of the model reader, geometry, formulations and code generator sources, which
    changes when one of them does (and not for other files)."""
    import shutil

    from symbio import __version__
    from symbio.kernels import store
    from symbio.model import load_model

    key = store.cache_key(load_model("upper_limb"), ("absolute_angles",))
    assert key.version == store.generator_fingerprint()
    assert key.version.startswith(__version__ + "+")
    src = Path(store.__file__).resolve().parent.parent
    copy = tmp_path / "symbio"
    for part in store.GENERATOR_PARTS:
        shutil.copytree(src / part, copy / part,
                        ignore=shutil.ignore_patterns("__pycache__"))
    before = store.sources_digest(copy)
    assert before == store.sources_digest(src)
    (copy / "solve.py").write_text("# not a generator file\n")
    assert store.sources_digest(copy) == before
    edited = copy / "codegen" / "printers.py"
    edited.write_text(edited.read_text() + "\n# an edit\n")
    assert store.sources_digest(copy) != before
