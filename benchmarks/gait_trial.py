"""The real trial (issue 16): ``symbio solve`` of OpenSim's gait10dof18musc walking trial
beside OpenSim's StaticOptimization, in the same run.

Model and trial: OpenSim's planar gait model scaled to subject01 and its walking trial
(gait10dof18musc by Ajay Seth, after Delp et al. 1990; CC BY 3.0; tests/data/
gait10dof18musc). The model is imported once (``symbio import-osim --loads``) and its
joint-angle kernels compiled once (untimed). Then, interleaved, ``--repeat`` times each:

- ``symbio solve subject01.toml --motion subject01_walk_IK.mot --loads
  subject01_walk_grf.xml --lowpass 6 --filter opensim --spline quintic --frames input
  --coords joint_angles --reserve 1 -q -o forces.csv`` — the whole command, start to exit,
  in a fresh process (151 frames, stress cost p = 2, OpenSim's reserves: the objective is
  OpenSim's Σa² + ΣR²);
- OpenSim 4's AnalyzeTool + StaticOptimization on ``subject01.osim`` with the trial's
  ExternalLoads, ``gait10dof_Reserve_Actuators.xml`` and its 6 Hz filter, activation
  exponent 2, convergence 1e-4 (the tightest at which it converges on every frame), in a
  subprocess: its ``run()`` time and the whole subprocess.

And in-process: symbio's solver alone (the static optimization of the 151 frames' built
problem, best of ``--repeat``) against OpenSim's ``run()``. Ratios are of times measured in
this run (best, and median over median). Both tools run with Python's bytecode cache
allowed, as for an installed wheel. Prints a table and, last, one JSON line.

    python benchmarks/gait_trial.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "gait10dof18musc"
OSIM = DATA / "subject01.osim"
IK = DATA / "subject01_walk_IK.mot"
GRF = DATA / "subject01_walk_grf.xml"
RESERVES = DATA / "gait10dof_Reserve_Actuators.xml"


def timed(cmd: list[str], env: dict, cwd: Path) -> tuple[float, str]:
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stderr[-2000:]}")
    return elapsed, proc.stdout


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    if importlib.util.find_spec("opensim") is None:
        raise SystemExit("this benchmark needs OpenSim (pip install 'symbio[opensim]'): the "
                         "model is imported from its .osim")
    work = Path(tempfile.mkdtemp(prefix="symbio-gait-"))
    # Python's bytecode cache allowed, as for an installed wheel (PYTHONDONTWRITEBYTECODE=1
    # would time the compilation of every module at every start), for both tools
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["SYMBIO_CACHE"] = str(work / "cache")
    toml = work / "subject01.toml"
    timed([sys.executable, "-m", "symbio.cli", "import-osim", str(OSIM), "-o", str(toml),
           "--loads", str(GRF)], env, work)
    solve = [sys.executable, "-m", "symbio.cli", "solve", str(toml), "--motion", str(IK),
             "--loads", str(GRF), "--lowpass", "6", "--filter", "opensim", "--spline",
             "quintic", "--frames", "input", "--coords", "joint_angles", "--reserve", "1",
             "-q", "-o", str(work / "forces.csv")]
    osim_so = [sys.executable, "-m", "symbio.opensim.static_opt", str(OSIM), str(IK),
               str(work / "so"), "--loads", str(GRF), "--actuators", str(RESERVES),
               "--tolerance", "1e-4", "--lowpass", "6"]
    t0 = time.perf_counter()
    timed(solve, env, work)  # compiles the kernels into the cache
    compile_s = time.perf_counter() - t0
    timed(osim_so, env, work)  # untimed first run of each
    cli, osim_whole, osim_run = [], [], []
    for _ in range(args.repeat):
        cli.append(timed(solve, env, work)[0])
        whole, out = timed(osim_so, env, work)
        osim_whole.append(whole)
        osim_run.append(float(re.search(r"static optimization: ([0-9.]+) s", out)[1]))

    # the solver alone, in-process
    os.environ["SYMBIO_CACHE"] = env["SYMBIO_CACHE"]
    from symbio.kernels import kernel_package
    from symbio.model import load_model
    from symbio.motion import load_motion
    from symbio.motion.formats.external_loads import read_external_loads
    from symbio.optimize import Cost, StaticOptimization
    from symbio.solve import build_problem

    model = load_model(toml)
    traj = load_motion(model, IK, spline="quintic", resample=1, output="samples", lowpass=6.0,
                       filter="opensim")
    traj = traj.with_loads(*read_external_loads(GRF, model, traj.t))
    kernels = kernel_package(model, ("joint_angles",)).load("auto")
    pb = build_problem(model, traj, "joint_angles", kernels)
    so = StaticOptimization(Cost("stress", 2), reserve=1.0)
    so.solve(pb)  # warm-up
    solver = []
    for _ in range(max(args.repeat, 5)):
        start = time.perf_counter()
        sol = so.solve(pb)
        solver.append(time.perf_counter() - start)
    K = len(traj.t)
    assert all(s == "optimal" for s in sol.status)

    best = {"cli": min(cli), "osim_run": min(osim_run), "osim_whole": min(osim_whole),
            "solver": min(solver)}
    med = {"cli": statistics.median(cli), "osim_run": statistics.median(osim_run),
           "osim_whole": statistics.median(osim_whole), "solver": statistics.median(solver)}
    print(f"subject01 walking trial, {K} frames, gait10dof18musc (18 muscles, 10 coordinates),"
          f" p = 2 with OpenSim's reserves; machine: {platform.machine()}, {os.cpu_count()} "
          f"cores, Python {platform.python_version()}; {args.repeat} repetitions, interleaved")
    print(f"{'':44s} {'best [s]':>10s} {'median [s]':>11s}")
    rows = [("symbio solve (whole command, kernels compiled)", "cli"),
            ("OpenSim StaticOptimization run()", "osim_run"),
            ("OpenSim subprocess (whole)", "osim_whole"),
            ("symbio solver alone (in-process)", "solver")]
    for label, key in rows:
        print(f"{label:44s} {best[key]:10.4f} {med[key]:11.4f}")
    print(f"{'symbio solve, first run (import + compile)':44s} {compile_s:10.1f}")
    cli_ratio = best["osim_run"] / best["cli"]
    solver_ratio = best["osim_run"] / best["solver"]
    print(f"end to end: OpenSim run() / symbio solve = {cli_ratio:.1f}x (best), "
          f"{med['osim_run'] / med['cli']:.1f}x (median)")
    print(f"solver: OpenSim run() / symbio's solver = {solver_ratio:.0f}x (best), "
          f"{med['osim_run'] / med['solver']:.0f}x (median); "
          f"{best['solver'] / K * 1e6:.1f} us per frame")
    print(json.dumps({
        "benchmark": "gait_trial", "frames": K, "symbio_solve_s": best["cli"],
        "opensim_run_s": best["osim_run"], "opensim_subprocess_s": best["osim_whole"],
        "symbio_solver_s": best["solver"], "end_to_end_ratio": cli_ratio,
        "end_to_end_ratio_median": med["osim_run"] / med["cli"],
        "solver_ratio": solver_ratio, "first_run_s": compile_s,
    }))


if __name__ == "__main__":
    main()
