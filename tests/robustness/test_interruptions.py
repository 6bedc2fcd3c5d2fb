"""Interrupted or failing runs lose nothing (issue 11; ../shared/DESIGN.md, "Trust").

Every command that writes — ``symbio compile``, ``symbio solve -o`` (.csv, .sto), ``symbio
study`` and ``reproduce``, ``symbio export-osim`` and ``import-osim`` — is killed with
SIGKILL at points of its run, among them the instant a temporary sibling of its output
appears and the instant the output itself changes. A reader must then find the complete
old output or the complete new one (byte-equal to a reference run's), never a truncated or
mixed one, and a later run must work (and sweep what the killed run left).

A full disk is simulated in-process for the Python API (writes fail with ENOSPC) and, for
the commands, with a file size limit in the child (``RLIMIT_FSIZE``: writes fail with
EFBIG): the old output survives, the command exits with status 2 and names the file.

OpenSim runs only in subprocesses (its bundled CasADi clashes with ours).
"""

from __future__ import annotations

import builtins
import errno
import hashlib
import os
import pathlib
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import symbio.atomic
from symbio.atomic import replacing_dir, replacing_file, replacing_path, write_text
from symbio.model import load_model

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "symbio" / "models"

#: parts of a package folder that are not compared byte for byte (the C library embeds
#: the path it was built at; it is checked against its recorded hash instead)
UNCOMPARED = {"__pycache__", "_build"}


# -- running and killing commands ------------------------------------------------------


def _cmd(*args) -> list[str]:
    return [sys.executable, "-m", "symbio.cli", *map(str, args)]


def _run(args, cwd: Path, *, preexec_fn=None, timeout: float = 600):
    return subprocess.run(
        _cmd(*args), cwd=cwd, capture_output=True, text=True, timeout=timeout,
        preexec_fn=preexec_fn,
    )


def _file_size_limit(nbytes: int):
    """A preexec_fn: the child may write no file beyond ``nbytes`` (writes past it fail
    with EFBIG; Python ignores SIGXFSZ), like a disk that is full."""

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))

    return limit


def _snapshot(path: Path):
    """What a reader finds at ``path``: the bytes of a file, {relative path: bytes} of a
    folder (without the C library builds), or None."""
    if path.is_dir():
        return {
            p.relative_to(path).as_posix(): p.read_bytes()
            for p in sorted(path.rglob("*"))
            if p.is_file() and not UNCOMPARED & set(p.relative_to(path).parts)
        }
    if path.is_file():
        return path.read_bytes()
    return None


def _stamp(path: Path):
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return None
    return (st.st_ino, st.st_mtime_ns, st.st_size)


def _size(path: Path) -> int:
    try:
        return os.stat(path).st_size if path.is_file() else 0
    except FileNotFoundError:
        return 0


def _siblings(path: Path) -> list[str]:
    """The temporary siblings of ``path`` (``.<name>.…``)."""
    try:
        return [n for n in os.listdir(path.parent) if n.startswith(f".{path.name}.")]
    except FileNotFoundError:
        return []


def _kill(args, cwd: Path, out: Path, when) -> int:
    """Run ``symbio args`` in ``cwd`` and SIGKILL it: ``when`` seconds after the start (a
    number), as soon as a temporary sibling of ``out`` appears ("sibling"), as soon as a
    temporary sibling file holds data ("written": it is being written), as soon as ``out``
    changes ("changed"), or a delay after one of those ((trigger, seconds)). Returns
    the exit status (−9 when killed, 0 when the run ended first)."""
    trigger, delay = (None, when) if isinstance(when, (int, float)) else (
        (when, 0.0) if isinstance(when, str) else when
    )
    before = _stamp(out)
    proc = subprocess.Popen(
        _cmd(*args), cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    start = time.monotonic()
    seen = start if trigger is None else None
    try:
        while proc.poll() is None and time.monotonic() - start < 600:
            now = time.monotonic()
            if seen is None:
                if trigger == "sibling":
                    hit = bool(_siblings(out))
                elif trigger == "written":
                    hit = any(_size(out.parent / n) for n in _siblings(out))
                else:
                    hit = _stamp(out) != before
                if hit:
                    seen = now
            if seen is not None and now - seen >= delay:
                break
            time.sleep(0.002 if trigger is None else 0.0002)
    finally:
        proc.kill()
        proc.wait()
    return proc.returncode


def _describe(now, old, new) -> str:
    if isinstance(now, dict) and isinstance(old, dict) and isinstance(new, dict):
        parts = []
        for f in sorted(set(now) | set(old) | set(new)):
            v = now.get(f)
            state = (
                "missing" if v is None else "new" if v == new.get(f) else
                "old" if v == old.get(f) else f"neither ({len(v)} bytes)"
            )
            parts.append(f"{f}: {state}")
        return "; ".join(parts)
    size = lambda b: "nothing" if b is None else f"{len(b)} bytes"  # noqa: E731
    return f"{size(now)} (old {size(old)}, new {size(new)})"


def _libraries_trusted(pkg: Path) -> None:
    """Every C library in a package has a recorded sha256 matching its bytes."""
    for lib in (pkg / "_build").glob("*.so") if (pkg / "_build").is_dir() else ():
        record = lib.with_name(lib.name + ".sha256")
        assert record.is_file(), f"{lib} has no recorded hash"
        assert record.read_text().strip() == hashlib.sha256(lib.read_bytes()).hexdigest()


#: the kills of the fast checks: the instant a temporary sibling of the output appears
#: (it is about to be written) and the instant the output changes (it was just renamed)
FAST = ("sibling", "changed")


def _points(duration: float):
    """The kills of the slow checks, for a run that takes ``duration`` seconds: at
    fractions of it, and at and after the instants of :data:`FAST`."""
    fractions = (0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 0.9, 0.97)
    return [
        *(f * duration for f in fractions), *FAST, "written",
        ("sibling", 0.01), ("sibling", 0.05), ("sibling", 0.3), ("changed", 0.001),
    ]


def _interrupted(
    tmp_path: Path, make_old, args, out_name: str, *, slow=False, points=FAST, check=None
):
    """Kill ``symbio args`` (which writes ``out_name`` in its working folder, where
    ``make_old(folder)`` put an old output first) at each of ``points`` (with ``slow``, at
    each of :func:`_points`): every time a reader finds the whole old or the whole new
    output (byte-equal to a run that was not interrupted); then a normal run works and
    leaves no temporary siblings. Returns [(when, exit status, "old" or "new")]."""
    duration = new = None
    if slow:  # a reference run first, to kill the others at fractions of its time
        ref = tmp_path / "ref"
        ref.mkdir()
        start = time.monotonic()
        done = _run(args, ref)
        duration = time.monotonic() - start
        assert done.returncode == 0, done.stderr
        new = _snapshot(ref / out_name)
    old_dir = tmp_path / "old"
    old_dir.mkdir()
    make_old(old_dir)
    old = _snapshot(old_dir / out_name)
    seen = []
    for i, when in enumerate(_points(duration) if slow else points):
        work = tmp_path / f"kill{i}"
        shutil.copytree(old_dir, work, symlinks=True)
        rc = _kill(args, work, work / out_name, when)
        seen.append((when, rc, _snapshot(work / out_name)))
        if check:
            check(work / out_name)
    done = _run(args, work)  # the last interrupted folder: a later run works
    assert done.returncode == 0, done.stderr
    assert not _siblings(work / out_name), "the killed run's temporary files are left"
    if new is None:
        new = _snapshot(work / out_name)
    else:
        assert _snapshot(work / out_name) == new
    assert old is not None and new is not None and old != new
    outcomes = []
    for when, rc, now in seen:
        if now != old and now != new:
            pytest.fail(f"killed at {when} (exit status {rc}): {out_name} holds neither the "
                        f"old nor the new output: {_describe(now, old, new)}")
        outcomes.append((when, rc, "old" if now == old else "new"))
    return outcomes


def _old_file(text: str, name: str):
    """An old output: a file holding ``text``."""
    return lambda folder: (folder / name).write_text(text)


def _old_report(folder: Path) -> None:
    """An old report folder (report.md and one of the tables a study writes)."""
    (folder / "rep").mkdir()
    (folder / "rep" / "report.md").write_text("# the old report\n")
    (folder / "rep" / "decomposition.csv").write_text("time\n0.0\n")


def _old_package(folder: Path) -> None:
    """An old package: the committed one of the 9-muscle model (issue 11: new 8-muscle
    kernels beside its manifest wrote 9-muscle outputs into 8-muscle buffers)."""
    shutil.copytree(ROOT / "generated" / "upper_limb_m4split", folder / "pkg")


# -- the commands, killed --------------------------------------------------------------


SOLVE = ("solve", "upper_limb", "-q", "--allow-infeasible")


@pytest.mark.parametrize(
    ("suffix", "points"), [(".csv", ("written", "changed")), (".sto", ("changed",))]
)
def test_solve_killed_leaves_the_old_or_the_new_results(tmp_path, suffix, points):
    out = f"results{suffix}"
    outcomes = _interrupted(
        tmp_path, _old_file("old results\n", out), (*SOLVE, "-o", out), out, points=points
    )
    if points[0] == "written":  # killed while writing: the old results, whole
        assert outcomes[0][1:] == (-signal.SIGKILL, "old"), outcomes


@pytest.mark.slow
@pytest.mark.parametrize("suffix", [".csv", ".sto"])
def test_solve_killed_at_many_points(tmp_path, suffix):
    out = f"results{suffix}"
    _interrupted(
        tmp_path, _old_file("old results\n", out), (*SOLVE, "-o", out), out, slow=True
    )


COMPILE = ("compile", "upper_limb", "--coords", "joint", "-q", "-o", "pkg")


def test_compile_killed_never_mixes_kernels_and_manifest(tmp_path):
    # 0.1 s after its temporary folder appears the compile is writing or building it
    points = (("sibling", 0.1), "changed")
    _interrupted(tmp_path, _old_package, COMPILE, "pkg", points=points, check=_libraries_trusted)


@pytest.mark.slow
def test_compile_killed_at_many_points(tmp_path):
    _interrupted(tmp_path, _old_package, COMPILE, "pkg", slow=True, check=_libraries_trusted)


STUDY = ("study", "decomposition", "upper_limb", "-o", "rep")


def test_study_killed_never_leaves_new_tables_beside_an_old_report(tmp_path):
    outcomes = _interrupted(tmp_path, _old_report, STUDY, "rep")
    # the kill at the instant the report's temporary folder appeared found the old report
    assert outcomes[0][1:] == (-signal.SIGKILL, "old"), outcomes


@pytest.mark.slow
def test_reproduce_killed_at_many_points(tmp_path):
    _interrupted(tmp_path, _old_report, ("reproduce", "-o", "rep"), "rep", slow=True)


def _opensim_available() -> bool:
    try:
        r = subprocess.run([sys.executable, "-c", "import opensim"], capture_output=True,
                           timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


needs_opensim = pytest.mark.skipif(
    not _opensim_available(),
    reason="opensim is not importable in a subprocess (pip install 'symbio[opensim]')",
)

EXPORT = ("export-osim", MODELS / "upper_limb_oi.toml", "-o", "model.osim")


@needs_opensim
@pytest.mark.slow
def test_export_osim_killed_leaves_the_old_or_the_new_model(tmp_path):
    _interrupted(tmp_path, _old_file("<OpenSimDocument/>\n", "model.osim"), EXPORT,
                 "model.osim", slow=True)


def _import_args(tmp_path: Path):
    """The command importing an .osim file (exported from the points model)."""
    done = _run(("export-osim", MODELS / "upper_limb_points.toml", "-o", "in.osim"), tmp_path)
    assert done.returncode == 0, done.stderr
    return ("import-osim", tmp_path / "in.osim", "-o", "model.toml")


@needs_opensim
@pytest.mark.slow
def test_import_osim_killed_leaves_the_old_or_the_new_model(tmp_path):
    _interrupted(tmp_path, _old_file("# old model\n", "model.toml"), _import_args(tmp_path),
                 "model.toml", slow=True)


# -- a full disk, for the commands (a file size limit in the child) --------------------


def _assert_failed_cleanly(done, out: Path, old, reason: str = "File too large") -> None:
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert "Traceback" not in done.stderr and "internal error" not in done.stderr
    assert "cannot write" in done.stderr and out.name in done.stderr, done.stderr
    assert reason in done.stderr, done.stderr
    assert _snapshot(out) == old, f"{out} was changed by the failed run"
    assert not _siblings(out), "temporary files are left"


@pytest.mark.parametrize("suffix", [".csv", ".sto"])
def test_solve_on_a_full_disk_keeps_the_old_results(tmp_path, suffix):
    out = tmp_path / f"results{suffix}"
    _old_file("old results\n", out.name)(tmp_path)
    old = _snapshot(out)
    done = _run((*SOLVE, "-o", out.name), tmp_path, preexec_fn=_file_size_limit(20_000))
    _assert_failed_cleanly(done, out, old)


def test_compile_on_a_full_disk_keeps_the_old_package(tmp_path):
    _old_package(tmp_path)
    old = _snapshot(tmp_path / "pkg")
    done = _run(COMPILE, tmp_path, preexec_fn=_file_size_limit(20_000))
    _assert_failed_cleanly(done, tmp_path / "pkg", old)


def test_study_on_a_full_disk_keeps_the_old_report(tmp_path):
    _old_report(tmp_path)
    old = _snapshot(tmp_path / "rep")
    done = _run(STUDY, tmp_path, preexec_fn=_file_size_limit(50_000))
    _assert_failed_cleanly(done, tmp_path / "rep", old)
    assert "rep/decomposition.csv" in done.stderr  # the file that did not fit


@needs_opensim
def test_export_osim_on_a_full_disk_keeps_the_old_model(tmp_path):
    _old_file("<OpenSimDocument/>\n", "model.osim")(tmp_path)
    old = _snapshot(tmp_path / "model.osim")
    done = _run(EXPORT, tmp_path, preexec_fn=_file_size_limit(4_000))
    # OpenSim reports no errno: the message says it could not write the model
    _assert_failed_cleanly(done, tmp_path / "model.osim", old, "OpenSim could not write")


@needs_opensim
@pytest.mark.slow
def test_import_osim_on_a_full_disk_keeps_the_old_model(tmp_path):
    args = _import_args(tmp_path)
    _old_file("# old model\n", "model.toml")(tmp_path)
    old = _snapshot(tmp_path / "model.toml")
    done = _run(args, tmp_path, preexec_fn=_file_size_limit(300))
    _assert_failed_cleanly(done, tmp_path / "model.toml", old)


# -- a full disk, for the Python API (ENOSPC in-process) -------------------------------


class _FullFile:
    """A file that takes ``room`` more characters, then fails like a full disk."""

    def __init__(self, fh, room: int):
        self._fh, self._room = fh, room

    def write(self, data):
        if len(data) > self._room:
            self._fh.write(data[: self._room])
            self._room = 0
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self._room -= len(data)
        return self._fh.write(data)

    def writelines(self, lines):
        for line in lines:
            self.write(line)

    def __getattr__(self, name):
        return getattr(self._fh, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._fh.close()


@pytest.fixture
def full_disk(monkeypatch):
    """Files opened for writing take 1000 characters, then fail with ENOSPC (every
    writer opens through :mod:`symbio.atomic`); os.replace fails with ENOSPC too (for
    the writers that want a path: matplotlib, ezc3d)."""
    real_open, real_replace = builtins.open, os.replace

    def opener(file, mode="r", *args, **kw):
        fh = real_open(file, mode, *args, **kw)
        return _FullFile(fh, 1000) if any(c in mode for c in "wax") else fh

    def replace(src, dst, **kw):
        if Path(src).name.startswith("."):  # a temporary sibling
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), os.fspath(src))
        return real_replace(src, dst, **kw)

    monkeypatch.setattr(symbio.atomic, "open", opener, raising=False)
    monkeypatch.setattr(pathlib.Path, "write_text", _full_write_text)
    monkeypatch.setattr(pathlib.Path, "write_bytes", _full_write_bytes)
    monkeypatch.setattr(os, "replace", replace)


def _full_write_text(self, data, encoding=None, errors=None, newline=None):
    if len(data) > 1000:
        with open(self, "w", encoding=encoding, errors=errors, newline=newline) as fh:
            fh.write(data[:1000])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), os.fspath(self))
    with open(self, "w", encoding=encoding, errors=errors, newline=newline) as fh:
        return fh.write(data)


def _full_write_bytes(self, data):
    with open(self, "wb") as fh:
        fh.write(bytes(data[:1000]))
    if len(data) > 1000:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), os.fspath(self))
    return len(data)


def _assert_kept(path: Path, old, exc: pytest.ExceptionInfo) -> None:
    assert exc.value.errno == errno.ENOSPC
    assert exc.value.filename == os.fspath(path), str(exc.value)  # not the temporary file
    assert _snapshot(path) == old
    assert not _siblings(path)


@pytest.fixture(scope="module")
def solution():
    from symbio.solve import solve_motion

    return solve_motion(load_model("upper_limb"), "synthetic", progress=False)


@pytest.mark.parametrize("suffix", [".csv", ".sto"])
def test_solution_save_on_a_full_disk_keeps_the_old_file(tmp_path, solution, suffix, request):
    path = tmp_path / f"results{suffix}"
    write_text(path, "old results\n")
    old = _snapshot(path)
    request.getfixturevalue("full_disk")
    with pytest.raises(OSError) as exc:
        solution.save(path)
    _assert_kept(path, old, exc)


def _motion_writers():
    from symbio.motion import MarkerData, load_motion, save_trajectory
    from symbio.motion.formats.c3d import write_c3d
    from symbio.motion.formats.csv_files import write_csv, write_markers_csv
    from symbio.motion.formats.sto import write_sto
    from symbio.motion.formats.trc import write_trc

    model = load_model("upper_limb")
    traj = load_motion(model, "synthetic")
    t = np.linspace(0.0, 1.0, 101)
    markers = MarkerData(
        t, {"S": np.column_stack([t, 2 * t]), "E": np.column_stack([np.sin(t), t])},
        synthetic=True, notes="a demonstration",
    )
    cols = {"S": traj.theta[:, 0], "E": traj.theta[:, 1]}
    return {
        "angles.csv": lambda p: write_csv(p, traj.t, cols),
        "angles.sto": lambda p: write_sto(p, traj.t, cols),
        "markers.csv": lambda p: write_markers_csv(p, markers),
        "markers.trc": lambda p: write_trc(p, markers),
        "markers.c3d": lambda p: write_c3d(p, markers),
        "trajectory.sto": lambda p: save_trajectory(p, traj),
        "trajectory.csv": lambda p: save_trajectory(p, traj),
    }


@pytest.mark.parametrize(
    "name",
    ["angles.csv", "angles.sto", "markers.csv", "markers.trc", "markers.c3d",
     "trajectory.sto", "trajectory.csv"],
)
def test_motion_writers_on_a_full_disk_keep_the_old_file(tmp_path, name, request):
    if name.endswith(".c3d"):
        pytest.importorskip("ezc3d")
    writer = _motion_writers()[name]
    path = tmp_path / name
    writer(path)  # a complete file first
    first = _snapshot(path)
    write_text(path, "old\n")
    old = _snapshot(path)
    request.getfixturevalue("full_disk")
    with pytest.raises(OSError) as exc:
        writer(path)
    _assert_kept(path, old, exc)
    assert first != old


def test_compile_model_on_a_full_disk_keeps_the_old_package(tmp_path, request):
    from symbio.codegen import compile_model

    out = tmp_path / "pkg"
    compile_model(load_model("upper_limb_m4split"), out, coords=["joint"], build_c=False)
    old = _snapshot(out)
    request.getfixturevalue("full_disk")
    with pytest.raises(OSError) as exc:
        compile_model(load_model("upper_limb"), out, coords=["joint"], build_c=False)
    assert exc.value.errno == errno.ENOSPC
    assert str(out) in str(exc.value) and ".new-" not in str(exc.value), str(exc.value)
    assert _snapshot(out) == old
    assert not _siblings(out)


def test_write_report_on_a_full_disk_keeps_the_old_report(tmp_path, request):
    from symbio.studies import write_report
    from symbio.studies.base import StudyResult

    def result(n):
        return StudyResult(
            name="demo", title="a demonstration", frames={"t": np.linspace(0, 1, n)},
            summary={}, metrics={}, conclusions=[], synthetic=True, draw=lambda d: [],
        )

    out = tmp_path / "rep"
    write_report([result(3)], out)
    old = _snapshot(out)
    request.getfixturevalue("full_disk")
    with pytest.raises(OSError) as exc:
        write_report([result(500)], out)
    assert exc.value.errno == errno.ENOSPC
    assert str(out / "demo.csv") in str(exc.value), str(exc.value)
    assert _snapshot(out) == old
    assert not _siblings(out)


def test_save_figure_on_a_full_disk_keeps_the_old_figure(tmp_path, request):
    from symbio.studies.figures import figure_axes, save_figure

    path = tmp_path / "fig.png"
    write_text(path, "old figure")
    old = _snapshot(path)
    fig, (ax,) = figure_axes(1)
    ax.plot([0, 1], [0, 1])
    request.getfixturevalue("full_disk")
    with pytest.raises(OSError) as exc:
        save_figure(fig, path, "a figure")
    _assert_kept(path, old, exc)


# -- symbio.atomic itself --------------------------------------------------------------


def test_an_exception_in_the_block_keeps_the_old_file_and_folder(tmp_path):
    path = tmp_path / "a.txt"
    write_text(path, "old\n")
    with pytest.raises(KeyboardInterrupt), replacing_file(path) as fh:
        fh.write("new, half")
        raise KeyboardInterrupt
    assert path.read_text() == "old\n" and not _siblings(path)
    folder = tmp_path / "d"
    with replacing_dir(folder) as tmp:
        (tmp / "x").write_text("old")
    with pytest.raises(RuntimeError), replacing_dir(folder) as tmp:
        (tmp / "x").write_text("new")
        raise RuntimeError
    assert _snapshot(folder) == {"x": b"old"} and not _siblings(folder)
    with pytest.raises(FileNotFoundError, match="nothing was written"), replacing_path(path):
        pass
    assert path.read_text() == "old\n"


def test_a_replaced_file_keeps_its_permissions(tmp_path):
    path = tmp_path / "private.csv"
    write_text(path, "old\n")
    path.chmod(0o600)
    write_text(path, "new\n")
    assert path.stat().st_mode & 0o777 == 0o600 and path.read_text() == "new\n"


def test_devices_are_written_directly_and_links_kept(tmp_path):
    write_text(os.devnull, "nothing\n")  # not replaced by a regular file
    assert not Path(os.devnull).is_file()
    target = tmp_path / "target.csv"
    write_text(target, "old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    write_text(link, "new\n")
    assert link.is_symlink() and target.read_text() == "new\n"


def test_leftovers_of_dead_writers_are_swept(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    path = tmp_path / "a.csv"
    (tmp_path / f".a.csv.tmp-{dead.pid}-0123abcd").write_text("half")
    (tmp_path / f".a.csv.new-{dead.pid}-0123abcd").mkdir()
    mine = tmp_path / f".a.csv.tmp-{os.getpid()}-0123abcd"  # a live writer's
    mine.write_text("in progress")
    other = tmp_path / ".a.csv.notes"  # not a temporary sibling
    other.write_text("keep")
    write_text(path, "new\n")
    assert sorted(_siblings(path)) == sorted([mine.name, other.name])
    # an old folder set aside just before an interruption (no atomic exchange) comes back
    aside = tmp_path / f".d.old-{dead.pid}-0123abcd"
    aside.mkdir()
    (aside / "x").write_text("old")
    with replacing_dir(tmp_path / "d") as tmp:
        assert (tmp_path / "d" / "x").read_text() == "old"
        (tmp / "x").write_text("new")
    assert (tmp_path / "d" / "x").read_text() == "new" and not _siblings(tmp_path / "d")


def test_c_library_builds_in_two_threads_at_once(tmp_path):
    """The loader's temporary library is unique per thread: two threads building the same
    library at once both get the package's library, complete and trusted."""
    import importlib.util

    from symbio.codegen import compile_model

    if not any(shutil.which(c) for c in ("cc", "gcc", "clang")):
        pytest.skip("no C compiler")
    out = tmp_path / "pkg"
    compile_model(load_model("upper_limb"), out, coords=["joint"], build_c=False)
    spec = importlib.util.spec_from_file_location("_pkg_c_loader", out / "_c.py")
    loader = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(loader)
    prefix = __import__("json").loads((out / "manifest.json").read_text())["prefix"]
    results, errors = [], []
    barrier = threading.Barrier(3)

    def build():
        barrier.wait()
        try:
            results.append(loader.build(out, prefix))
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=build) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert len(set(results)) == 1 and results[0].parent == out / "_build", results
    _libraries_trusted(out)
    assert [p.name for p in (out / "_build").iterdir() if p.name.startswith(".")] == []
