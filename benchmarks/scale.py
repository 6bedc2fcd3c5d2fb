"""Long motions end to end (issue 13, scale): ``symbio solve`` of 10⁶ frames, time and memory,
and the results writer per frame.

Writes a ``.mot`` of ``--frames`` frames at 200 Hz (the upper limb's flexion profiles
repeated every 1.79 s, joint angles in degrees, symbio's own writer), compiles the kernels
once (absolute angles), then runs, ``--repeat`` times each in a fresh process:

- ``symbio solve upper_limb --motion long.mot -o long.csv -q`` (stress, p = 2, the
  defaults): the whole command, start to exit, and its peak resident memory;
- the same with ``-o long.sto`` (OpenSim's layout: forces and activations);
- the same without ``-o`` (the summary only): the difference is what writing the results
  adds to the command (the rows are written while the next chunk is solved).

Each round runs the three once, into new files (the previous outputs removed and the disk
synced first).

Then, in this process, the results writer alone on ``--write-frames`` solved frames
(:class:`symbio.solve.ResultWriter`, CSV), with each row formatter available: Python's
``repr`` and Polars (the ``fast`` extra), in µs per frame, into a new file and onto the
previous run's output, beside the disk's own cost: the same bytes written and synced.
Targets: 10⁶ frames in ≤ 10 s and ≤ 1 GB; output ≤ 1 µs per frame.
Prints a table and, last, one JSON line.

    python benchmarks/scale.py [--frames 1000000] [--repeat 3] [--write-frames 200000]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from symbio import tabular
from symbio.model import load_model
from symbio.motion.io import write_sto
from symbio.solve import ResultWriter, solve_chunks

#: runs a command and prints its peak resident memory [kB] (the child's own)
_MEASURE = (
    "import resource, subprocess, sys, time\n"
    "t = time.perf_counter()\n"
    "rc = subprocess.run(sys.argv[1:], stdout=subprocess.DEVNULL).returncode\n"
    "wall = time.perf_counter() - t\n"
    "print(rc, wall, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
)


def symbio_command() -> list[str]:
    script = Path(sys.executable).with_name("symbio")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "symbio.cli"]


def long_motion(path: Path, n: int) -> Path:
    t = np.arange(n) / 200.0
    c = (1 - np.cos(2 * np.pi * t / 1.79)) / 2
    write_sto(path, t, {"S": np.deg2rad(30 * c), "E": np.deg2rad(10 + 100 * c)},
              in_degrees=True, name="long")
    return path


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, peak memory MB) of ``cmd`` in a fresh process."""
    out = subprocess.run([sys.executable, "-c", _MEASURE, *cmd], capture_output=True,
                         text=True, check=True).stdout.split()
    rc, wall, kb = int(out[0]), float(out[1]), int(out[2])
    if rc != 0:
        raise SystemExit(f"{' '.join(cmd)} exited with {rc}")
    return wall, kb / 1024


def cleared(*paths: Path) -> None:
    """``paths`` removed (those that exist) and the disk synced: earlier runs' write-back
    and discards done before a clock starts."""
    for f in paths:
        f.unlink(missing_ok=True)
    os.sync()


def writer_speed(parts, out: Path, engine: str, repeat: int, *, replace: bool) -> float:
    """Best µs per frame of writing ``parts`` with ``engine`` into a new file (the previous
    run's output removed and the disk synced before the clock starts), or, ``replace``,
    onto the previous run's output (what re-running a command does: the old file's blocks
    are freed by the rename, which this disk's online discard makes cost some ms/100 MB)."""
    n = sum(len(p.time) for p in parts)
    best = float("inf")
    for k in range(repeat + replace):  # replacing: a first run leaves a file to replace
        cleared(*(() if replace else (out, Path(f"{out}.json"))))
        t = time.perf_counter()
        with ResultWriter(out, engine=engine) as w:
            for p in parts:
                w.add(p)
        if not (replace and k == 0):
            best = min(best, time.perf_counter() - t)
    return best / n * 1e6


def disk_floor(data: bytes, out: Path, frames: int, repeat: int) -> float:
    """Best µs per frame of writing ``data`` (the writer's output, already formatted) into
    a new file and syncing it: what the disk alone costs, the floor under any writer that
    leaves its output on the disk."""
    best = float("inf")
    for _ in range(repeat):
        cleared(out)
        t = time.perf_counter()
        with open(out, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        best = min(best, time.perf_counter() - t)
    out.unlink()
    return best / frames * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write-frames", type=int, default=200_000)
    args = ap.parse_args()

    work = Path(tempfile.mkdtemp(prefix="symbio-scale-"))
    motion = long_motion(work / "long.mot", args.frames)
    kernels = work / "kernels"
    subprocess.run([*symbio_command(), "compile", "upper_limb", "-o", str(kernels),
                    "--coords", "absolute_angles", "-q"], check=True,
                   stdout=subprocess.DEVNULL)
    # each variant once per round (a drifting machine touches all alike), into new files
    variants = {"": [], ".csv": [], ".sto": []}  # "": no output (the summary only)
    for _ in range(args.repeat):
        for suffix, runs in variants.items():
            out = ["-o", str(work / f"long{suffix}")] if suffix else []
            cleared(*(f for f in work.glob("long*.*") if f.suffix != ".mot"))
            runs.append(timed([*symbio_command(), "solve", "upper_limb", "--motion",
                               str(motion), "--kernels", str(kernels), *out, "-q"]))
    rows = []
    for suffix, runs in variants.items():
        walls, mems = [r[0] for r in runs], [r[1] for r in runs]
        rows.append({"run": f"symbio solve -o long{suffix}" if suffix else
                     "symbio solve (no output)", "frames": args.frames,
                     "best_s": min(walls), "median_s": float(np.median(walls)),
                     "peak_mb": max(mems)})
    # what writing the results adds to the command (it overlaps the solving)
    output_cost = {r["run"]: (r["best_s"] - rows[0]["best_s"]) / args.frames * 1e6
                   for r in rows[1:]}

    model = load_model("upper_limb")
    first = long_motion(work / "first.mot", args.write_frames)
    parts = list(solve_chunks(model, first, kernels_dir=kernels, resample=1, output="samples"))
    engines = ["python"] + (["polars"] if tabular.polars_available() else [])
    writes = {e: writer_speed(parts, work / "w.csv", e, args.repeat, replace=False)
              for e in engines}
    replacing = {e: writer_speed(parts, work / "r.csv", e, args.repeat, replace=True)
                 for e in engines}
    floor = disk_floor((work / "w.csv").read_bytes(), work / "floor.csv",
                       sum(len(p.time) for p in parts), args.repeat)
    shutil.rmtree(work)  # some hundred MB of motions and results

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, NumPy {np.__version__}")
    print(f"\n{'run':34s} {'frames':>9s} {'best s':>8s} {'median s':>9s} {'peak MB':>8s} "
          f"{'µs/frame':>9s}")
    print("-" * 82)
    for r in rows:
        print(f"{r['run']:34s} {r['frames']:9d} {r['best_s']:8.2f} {r['median_s']:9.2f} "
              f"{r['peak_mb']:8.0f} {r['best_s'] / r['frames'] * 1e6:9.2f}")
    print(f"\nresults writer (CSV, {args.write_frames} frames, {len(parts)} chunks; best of "
          f"{args.repeat}):")
    for e, us in writes.items():
        print(f"  rows by {e:7s} {us:6.2f} µs per frame into a new file, "
              f"{replacing[e]:6.2f} onto an existing one")
    print(f"  the same bytes written and synced (the disk alone) {floor:6.2f} µs per frame: "
          + ", ".join(f"{e} {us / floor:.2f}x" for e, us in writes.items() if e != "python"))
    print("  writing added to the command (best with output - best without): "
          + ", ".join(f"{k[len('symbio solve '):]} {us:.2f}" for k, us in output_cost.items())
          + " µs per frame")
    csv_row = rows[1]
    print(f"\ntargets: 10^6 frames <= 10 s: {csv_row['best_s']:.2f} s; <= 1 GB: "
          f"{csv_row['peak_mb']:.0f} MB; output <= 1 µs/frame: in the command "
          f"{output_cost[csv_row['run']]:.2f}, the writer alone "
          + ", ".join(f"{e} {us:.2f}" for e, us in writes.items()))
    print(json.dumps({"benchmark": "scale", "runs": rows, "writer_us_per_frame": writes,
                      "writer_replacing_us_per_frame": replacing,
                      "disk_floor_us_per_frame": floor,
                      "output_cost_in_command_us_per_frame": output_cost,
                      "write_frames": args.write_frames}))


if __name__ == "__main__":
    main()
