"""End-to-end speed of ``symbio solve`` against OpenSim's StaticOptimization (issue 13).

Writes a ``.mot`` of the upper limb's SYNTHETIC task at ``--frames`` frames (joint angles
in degrees, symbio's own writer), compiles the kernels of the models once (absolute angles,
the default set), then times, in fresh processes, ``--repeat`` times each and interleaved:

- ``symbio solve upper_limb --motion motion.mot --kernels DIR -o forces.csv -q`` (stress,
  p = 2, the defaults) — the whole command, start to exit;
- the same for ``upper_limb_points`` (all eight muscles as origin–insertion paths: the model
  OpenSim can represent, exported with ``symbio export-osim``);
- when ``opensim`` is importable: OpenSim 4's AnalyzeTool + StaticOptimization on the
  exported ``upper_limb_points`` and the same ``.mot`` (activation exponent 2, convergence
  1e-9, in a subprocess: ``python -m symbio.opensim.static_opt``), reporting its
  ``tool.run()`` time and the whole subprocess.

symbio refits the motion's splines on 4× its samples (seed 004, §4) and so solves 4 × 359 =
1436 frames where OpenSim solves 359. The ratio is OpenSim's ``run()`` over the whole
``symbio solve`` on the same model and motion, both measured in this run (best of the
repetitions, and median over median), after one untimed run of each command (Python's
bytecode cache allowed, as for an installed wheel). Prints a table and, last, one JSON
line.

    python benchmarks/cli_speed.py [--frames 359] [--repeat 5] [--keep DIR]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from symbio.model import load_model
from symbio.motion import synthetic_trajectory
from symbio.motion.io import write_sto

MODELS = ("upper_limb", "upper_limb_points")
OPENSIM_MODEL = "upper_limb_points"


def symbio_command() -> list[str]:
    """The ``symbio`` console script of this interpreter (as a user runs it), else
    ``python -m symbio.cli``."""
    script = Path(sys.executable).with_name("symbio")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "symbio.cli"]


#: the environment of the timed commands: this one, with Python's bytecode cache allowed
#: (an installed wheel ships its compiled modules; PYTHONDONTWRITEBYTECODE=1 would time
#: the compilation of every module of an editable checkout at each start)
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def run(cmd: list[str], cwd: Path) -> tuple[float, str]:
    """Run ``cmd``; its wall time [s] (start to exit) and stdout. Raises on failure."""
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=ENV)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}")
    return elapsed, proc.stdout


def write_motion(path: Path, frames: int) -> Path:
    """The upper limb's synthetic task at ``frames`` frames as an OpenSim .mot (degrees)."""
    traj = synthetic_trajectory(load_model("upper_limb"), frames=frames)
    columns = {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)}
    return write_sto(path, traj.t, columns, in_degrees=True, synthetic=True,
                     source="synthetic", notes=f"SYNTHETIC task, {frames} frames")


def summary(times: list[float]) -> dict[str, float]:
    return {"best": min(times), "median": statistics.median(times), "n": len(times)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=359)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--keep", help="work in this folder (kept) instead of a temporary one")
    args = ap.parse_args()

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="symbio-cli-speed-"))
    work.mkdir(parents=True, exist_ok=True)
    symbio = symbio_command()
    env_note = os.environ.get("SYMBIO_CACHE", "(default)")
    try:
        mot = write_motion(work / "motion.mot", args.frames)
        compile_s = {}
        for name in MODELS:
            compile_s[name], _ = run(
                [*symbio, "compile", name, "-o", str(work / f"k_{name}"),
                 "--coords", "absolute_angles", "-q"], work)
        with_opensim = importlib.util.find_spec("opensim") is not None
        osim = work / f"{OPENSIM_MODEL}.osim"
        if with_opensim:
            run([*symbio, "export-osim", OPENSIM_MODEL, "-o", str(osim)], work)

        solve: dict[str, list[float]] = {name: [] for name in MODELS}
        os_run: list[float] = []
        os_proc: list[float] = []
        frames_solved = None
        for rep in range(-1, args.repeat):  # rep -1: one untimed warm-up run of each
            for name in MODELS:
                t, out = run(
                    [*symbio, "solve", name, "--motion", str(mot), "--kernels",
                     str(work / f"k_{name}"), "-o", str(work / f"forces_{name}.csv"), "-q"],
                    work)
                if rep >= 0:
                    solve[name].append(t)
                m = re.search(r": (\d+) frames", out)
                frames_solved = int(m.group(1)) if m else frames_solved
            if with_opensim:
                t, out = run([sys.executable, "-m", "symbio.opensim.static_opt", str(osim),
                              str(mot), str(work / f"so{rep + 1}")], work)
                if rep >= 0:
                    os_proc.append(t)
                    os_run.append(
                        float(re.search(r"static optimization: ([0-9.]+) s", out)[1]))
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)

    rows = [(f"symbio solve {name} (whole command)", summary(solve[name])) for name in MODELS]
    if with_opensim:
        rows.append((f"OpenSim StaticOptimization {OPENSIM_MODEL}: tool.run()",
                     summary(os_run)))
        rows.append((f"OpenSim StaticOptimization {OPENSIM_MODEL}: whole subprocess",
                     summary(os_proc)))
    print(f"{args.frames}-frame .mot of the SYNTHETIC task; symbio solves {frames_solved} "
          f"frames (the file's own, symbio's default), OpenSim {args.frames}; "
          f"{args.repeat} repetitions, "
          f"interleaved, after a warm-up run; machine: {platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}; SYMBIO_CACHE={env_note}")
    print("kernels compiled once: " + ", ".join(f"{n} {s:.1f} s" for n, s in compile_s.items()))
    print()
    print(f"{'run':<62} {'best s':>8} {'median s':>9}")
    print("-" * 81)
    for label, s in rows:
        print(f"{label:<62} {s['best']:8.3f} {s['median']:9.3f}")
    figures: dict = {
        "frames": args.frames, "frames_solved": frames_solved, "repeat": args.repeat,
        "compile_s": compile_s,
        "symbio_solve_s": {n: summary(solve[n]) for n in MODELS},
    }
    if with_opensim:
        same = summary(solve[OPENSIM_MODEL])
        best_ratio = min(os_run) / same["best"]
        median_ratio = statistics.median(os_run) / same["median"]
        figures["opensim_run_s"] = summary(os_run)
        figures["opensim_subprocess_s"] = summary(os_proc)
        figures["ratio_opensim_run_over_symbio"] = {"best": best_ratio, "median": median_ratio}
        print()
        print(f"OpenSim run() / symbio solve ({OPENSIM_MODEL}, same model and motion): "
              f"{best_ratio:.1f}x (best), {median_ratio:.1f}x (median)")
    else:
        print("\nopensim is not installed: no OpenSim comparison")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
