"""Frames per second of the physiological static optimization (issue 15): Phys. 2 and
Phys. 3 beside the ideal model, and beside OpenSim's StaticOptimization with
``use_muscle_physiology`` in the same run.

The model is ``upper_limb_points`` (straight-line paths, which OpenSim can represent) with a
rigid-tendon Hill unit on every muscle (tendon slack length half the shortest musculotendon
length over the joints' ranges, optimal fibre length the rest of the mean length), on the
SYNTHETIC task with a fixed support. symbio solves in-process with its kernels compiled
(best of ``--repeat`` after a warm-up; stress cost, p = 2, the motion's own samples, quintic
splines as OpenSim's); OpenSim's ``run()`` of the AnalyzeTool is timed inside its
subprocess (``python -m symbio.opensim.static_opt ... --physiology``, activation exponent
2, convergence 1e-9). Prints a table and, last, one JSON line.

    python benchmarks/physiology.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from symbio.geometry.posture import path_length
from symbio.model import load_model, model_to_document, set_parameter
from symbio.motion import load_motion
from symbio.motion.io import write_sto
from symbio.solve import solve_motion


def hill_points_model():
    """The points upper limb, support fixed, with a Hill unit on every muscle."""
    model = set_parameter(load_model("upper_limb_points"), "support.motion", "fixed")
    traj = load_motion(model, "synthetic")
    for mu in model.muscles:
        ls = np.array([path_length(model, dict(zip(traj.joint_names, th, strict=True)), mu)
                       for th in traj.theta[::5]])
        # half the shortest length over the joints' whole ranges (the model's check)
        slack = 0.5 * min(path_length(model, {"S": s, "E": e}, mu)
                          for s in np.linspace(*model.joint("S").range, 13)
                          for e in np.linspace(*model.joint("E").range, 13))
        model = set_parameter(model, f"muscles.{mu.name}.physiology", {
            "optimal_fiber_length": float(ls.mean() - slack),
            "tendon_slack_length": float(slack)})
    return model, traj


def best_time(fn, repeat: int) -> float:
    fn()  # warm-up: kernels loaded, solvers built
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    import tomlkit

    model, traj = hill_points_model()
    work = Path(tempfile.mkdtemp(prefix="symbio-phys-"))
    mot = write_sto(work / "motion.mot", traj.t,
                    {j: traj.theta[:, k] for k, j in enumerate(traj.joint_names)},
                    in_degrees=True)
    motion = load_motion(model, mot, resample=1, output="samples", spline="quintic")
    K = len(motion)
    rows = {}
    for name in ("ideal", "phys2", "phys3"):
        t = best_time(lambda name=name: solve_motion(model, motion, muscles=name), args.repeat)
        rows[name] = t
    opensim_run = None
    if importlib.util.find_spec("opensim") is not None:
        toml = work / "hill.toml"
        toml.write_text(tomlkit.dumps(model_to_document(model)))
        osim = work / "hill.osim"
        subprocess.run([sys.executable, "-m", "symbio.opensim.export", str(toml), str(osim)],
                       check=True, capture_output=True, cwd=work)
        proc = subprocess.run(
            [sys.executable, "-m", "symbio.opensim.static_opt", str(osim), str(mot),
             str(work / "so"), "--physiology"], check=True, capture_output=True, text=True,
            cwd=work)
        opensim_run = float(re.search(r"static optimization: ([0-9.]+) s", proc.stdout)[1])

    print(f"physiological static optimization, {K} frames (upper_limb_points with Hill "
          f"units, stress p = 2); machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}; best of {args.repeat}")
    print(f"{'':28s} {'time [s]':>10s} {'frames/s':>10s} {'× OpenSim':>10s}")
    figures: dict[str, float | int | None] = {"benchmark": "physiology", "frames": K}
    for name, t in rows.items():
        ratio = "" if opensim_run is None else f"{opensim_run / t:10.1f}"
        print(f"symbio {name:21s} {t:10.4f} {K / t:10.0f} {ratio}")
        figures[f"{name}_frames_per_s"] = K / t
        if opensim_run is not None:
            figures[f"{name}_speedup_vs_opensim"] = opensim_run / t
    if opensim_run is not None:
        print(f"{'OpenSim SO physiology run()':28s} {opensim_run:10.4f} {K / opensim_run:10.0f}")
        figures["opensim_frames_per_s"] = K / opensim_run
    else:
        print("OpenSim not importable: no comparison")
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
