"""Long motions: solved and written in chunks, with the numbers of one solve (issue 13, scale;
issue 11, bounded memory)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import symbio.solve as solve_mod
from symbio.model import load_model
from symbio.motion import load_motion
from symbio.solve import MotionSolution, ResultWriter, solve_chunks, solve_motion

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def points_overhead():
    """A motion with infeasible frames in its middle (the overhead task of the
    origin–insertion model: 262 of 360 frames feasible)."""
    model = load_model("upper_limb_points")
    return model, load_motion(model, "synthetic", task="overhead", allow_out_of_range=True)


def _same(a: MotionSolution, b: MotionSolution) -> None:
    assert np.array_equal(a.time, b.time)
    assert np.array_equal(a.status, b.status)
    for name in ("sigma", "force", "residual", "theta"):
        assert np.array_equal(getattr(a, name), getattr(b, name), equal_nan=True), name
    for j in a.reactions:
        assert np.array_equal(a.reactions[j], b.reactions[j], equal_nan=True), j


@pytest.mark.parametrize("cost", ["stress", "force", "relative", "power", "volume",
                                  "pseudoinverse"])
def test_chunks_give_the_numbers_of_one_solve(points_overhead, cost):
    model, traj = points_overhead
    whole = solve_motion(model, traj, cost=cost)
    parts = list(solve_chunks(model, traj, cost=cost, chunk_frames=97))
    assert [len(x.time) for x in parts] == [97, 97, 97, 69]
    joined = MotionSolution.concatenate(parts)
    _same(whole, joined)
    assert joined.problem is None and whole.problem is not None
    assert joined.solution.n_frames == 360
    assert np.array_equal(joined.solution.at_upper, whole.solution.at_upper)
    # what the run says of itself is the same: counts, frames without a solution, peaks
    assert joined.summary() == whole.summary()
    assert joined.metadata() == whole.metadata()


@pytest.mark.parametrize("kw", [dict(reserve=10.0), dict(coords="natural")])
def test_chunks_with_reserves_and_in_natural_coordinates(points_overhead, kw):
    model, traj = points_overhead
    whole = solve_motion(model, traj, **kw)
    joined = solve_motion(model, traj, chunk_frames=50, **kw)
    _same(whole, joined)
    if "reserve" in kw:
        assert np.array_equal(whole.reserve, joined.reserve, equal_nan=True)
    assert whole.summary() == joined.summary()


def test_chunks_in_natural_coordinates_with_reserves_agree_to_rounding(points_overhead):
    """The frames the active set does not certify here (24) are solved by qpOASES in one
    mapped call per chunk, whose answers differ in their last digits with the frames it
    is given together (5e-12 N seen; reserves of 1e-30 N become 1e-22 N)."""
    model, traj = points_overhead
    kw = dict(coords="natural", reserve=10.0)
    whole = solve_motion(model, traj, **kw)
    joined = solve_motion(model, traj, chunk_frames=50, **kw)
    assert np.array_equal(whole.status, joined.status)
    ok = whole.status == "optimal"
    err = np.abs(whole.force[ok] - joined.force[ok]) / whole.force_max
    assert err.max() < 1e-9


def test_nlp_costs_in_chunks_agree_to_the_solvers_tolerance(points_overhead):
    """IPOPT warm-starts each frame from the one before; a chunk's first frame starts
    cold, so the chunks agree with one solve to the solver's tolerance, not to the bit."""
    model, traj = points_overhead
    whole = solve_motion(model, traj, cost="stress", p=3)
    joined = solve_motion(model, traj, cost="stress", p=3, chunk_frames=100)
    assert np.array_equal(whole.status, joined.status)
    ok = whole.status == "optimal"
    err = np.abs(whole.force[ok] - joined.force[ok]) / whole.force_max
    assert err.max() < 1e-8


def test_costs_scaled_by_the_whole_motion_are_solved_in_one_piece(points_overhead):
    """The power cost's regularization is a fraction of the largest shortening speed of
    the motion: chunks would each take their own."""
    from symbio.optimize import Cost

    model, traj = points_overhead
    cost = Cost("power", 2, regularization=0.1)
    parts = list(solve_chunks(model, traj, cost=cost, chunk_frames=50))
    assert len(parts) == 1
    assert len(list(solve_chunks(model, traj, cost="power", reserve=1.0,
                                 chunk_frames=50))) == 1
    assert len(list(solve_chunks(model, traj, cost="power", chunk_frames=50))) == 8


def test_bad_chunk_sizes_are_errors():
    model = load_model("upper_limb")
    for bad in (0, -3, 2.5):
        with pytest.raises(solve_mod.SolveError, match="chunk_frames"):
            next(solve_chunks(model, "synthetic", chunk_frames=bad))


@pytest.mark.parametrize("suffix", [".csv", ".sto"])
def test_the_streamed_file_is_the_file_of_one_solve(tmp_path, points_overhead, suffix):
    model, traj = points_overhead
    whole = solve_motion(model, traj)
    one = whole.save(tmp_path / f"one{suffix}")
    with ResultWriter(tmp_path / f"many{suffix}") as w:
        for part in solve_chunks(model, traj, chunk_frames=64):
            w.add(part)
    assert len(w.written) == len(one)
    for a, b in zip(one, w.written, strict=True):
        text_a = a.read_text().replace("one", "many")
        assert text_a == b.read_text(), b.name
    if suffix == ".csv":
        frame = pd.read_csv(w.written[0])
        assert len(frame) == 360 and (frame.status == "optimal").sum() == 262
        # against the solution's own columns (not through the writer)
        ref = whole.to_dataframe()
        assert list(frame.columns) == list(ref.columns)
        assert (frame.status == ref.status).all()
        np.testing.assert_array_equal(frame.drop(columns="status").to_numpy(),
                                      ref.drop(columns="status").to_numpy())
        meta = json.loads(w.written[-1].read_text())
        assert meta["frames_without_solution"] == [
            int(k) for k in np.flatnonzero(whole.status != "optimal")
        ]


def test_the_command_line_streams_long_motions_in_chunks(tmp_path, monkeypatch, capsys):
    """symbio solve with a chunk of 100 frames writes what one solve writes."""
    from symbio.cli import main

    main(["solve", "upper_limb", "-o", str(tmp_path / "one.csv"), "-q"])
    one = capsys.readouterr().out
    monkeypatch.setattr(solve_mod, "CHUNK_FRAMES", 100)
    sizes = []
    real = solve_mod._solve_frames

    def counted(model, fm, method, traj, *args, **kw):
        sizes.append(len(traj))
        return real(model, fm, method, traj, *args, **kw)

    monkeypatch.setattr(solve_mod, "_solve_frames", counted)
    main(["solve", "upper_limb", "-o", str(tmp_path / "many.csv"), "-q"])
    assert sizes == [100, 100, 100, 60]
    many = capsys.readouterr().out
    assert one.replace("one", "many") == many
    assert (tmp_path / "one.csv").read_text() == (tmp_path / "many.csv").read_text()


def test_an_interrupted_stream_leaves_the_old_results(tmp_path):
    model = load_model("upper_limb")
    out = tmp_path / "r.csv"
    solve_motion(model, "synthetic").save(out)
    before = out.read_bytes(), Path(str(out) + ".json").read_bytes()

    def interrupted():
        chunks = solve_chunks(model, "synthetic", chunk_frames=100)
        yield next(chunks)
        yield next(chunks)
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt), ResultWriter(out) as w:
        for part in interrupted():
            w.add(part)
    assert (out.read_bytes(), Path(str(out) + ".json").read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.csv.json"]


def test_a_writer_with_no_frames_writes_nothing(tmp_path):
    with pytest.raises(solve_mod.SolveError, match="no frames"), ResultWriter(tmp_path / "r.csv"):
        pass
    assert list(tmp_path.iterdir()) == []


def test_studies_refuse_motions_longer_than_they_can_hold(monkeypatch):
    from symbio.motion import MotionError
    from symbio.studies import CostsStudy, base

    monkeypatch.setattr(base, "MAX_STUDY_FRAMES", 100)
    model = load_model("upper_limb")
    with pytest.raises(MotionError, match="a study solves at most 100 frames"):
        CostsStudy().run(model, load_motion(model, "synthetic"))


@pytest.mark.slow
def test_a_million_frames_are_solved_and_written_in_bounded_memory(tmp_path):
    """The issue's scale: 10⁶ frames of a .mot (the synthetic task's profiles repeated at
    200 Hz) through ``symbio solve -o`` in one process under 1 GB (before: 14 GB and a
    refusal); every frame optimal and written."""
    n = 1_000_000
    t = np.arange(n) / 200.0
    c = (1 - np.cos(2 * np.pi * t / 1.79)) / 2
    path = tmp_path / "long.mot"
    body = np.column_stack([t, 30 * c, 10 + 100 * c])
    with open(path, "w") as fh:
        fh.write(f"long\nversion=1\nnRows={n}\nnColumns=3\ninDegrees=yes\nendheader\n"
                 "time\tS\tE\n")
        np.savetxt(fh, body, delimiter="\t", fmt="%.17g")
    out = tmp_path / "long.csv"
    code = (
        "import resource, sys\n"
        "from symbio.cli import main\n"
        f"rc = main(['solve', 'upper_limb', '--motion', {str(path)!r}, '-o', {str(out)!r},"
        " '-q'])\n"
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n"
        "sys.exit(rc)\n"
    )
    env = {**os.environ}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=600)
    assert run.returncode == 0, run.stderr
    peak_kb = int(run.stdout.strip().splitlines()[-1])
    assert peak_kb < 1024 * 1024, f"peak memory {peak_kb / 1024:.0f} MB"
    assert "optimal 1000000, infeasible 0, failed 0" in run.stdout
    frame = pd.read_csv(out, usecols=["time", "status", "F_m8"])
    assert len(frame) == n and (frame.status == "optimal").all()
    assert np.array_equal(frame.time.to_numpy(), t)


@pytest.mark.skipif(not __import__("symbio.tabular").tabular.polars_available(),
                    reason="polars not installed")
def test_the_polars_rows_read_back_as_the_python_rows(tmp_path, points_overhead):
    model, traj = points_overhead
    parts = list(solve_chunks(model, traj, chunk_frames=150))
    frames = {}
    for engine in ("python", "polars"):
        with ResultWriter(tmp_path / f"{engine}.csv", engine=engine) as w:
            for part in parts:
                w.add(part)
        frames[engine] = pd.read_csv(w.written[0])
    a, b = frames["python"], frames["polars"]
    assert list(a.columns) == list(b.columns) and (a.status == b.status).all()
    np.testing.assert_array_equal(a.drop(columns="status").to_numpy(),
                                  b.drop(columns="status").to_numpy())


def test_each_chunk_goes_to_the_disk_while_the_next_is_written(tmp_path, points_overhead,
                                                              monkeypatch):
    """The writer syncs every chunk's rows as it goes (the close then has only the last to
    flush), on the file it writes; a pipe or device (-o /dev/stdout) is not synced."""
    model, traj = points_overhead
    parts = list(solve_chunks(model, traj, chunk_frames=100))
    synced = []
    real = solve_mod._data_sync
    monkeypatch.setattr(solve_mod, "_data_sync", lambda fd: (synced.append(
        os.fstat(fd).st_size), real(fd)))
    with ResultWriter(tmp_path / "r.csv") as w:
        for part in parts:
            w.add(part)
    assert len(synced) == len(parts) == 4
    assert synced == sorted(synced) and synced[-1] == (tmp_path / "r.csv").stat().st_size
    r, wfd = os.pipe()
    try:
        real(wfd)  # nothing to sync on a pipe: no error
    finally:
        os.close(r)
        os.close(wfd)
