"""Frames per second of symbio.optimize on the SYNTHETIC 360-frame task of the bundled upper
limb, with the problems ``symbio solve`` builds (from the kernels; the NLPs from the emitted
CasADi functions).

Joint form (absolute angles): 2 dof, 8 muscles; natural form: 6 coordinates, 4 constraints.
Each entry is the best of ``--repeat`` timed solves after one warm-up solve (which builds and
caches the CasADi solvers; its time is shown separately as "first"). The machine's other load
makes single timings noisy; the best-of is the figure to compare.

    python benchmarks/optimize_speed.py [--frames 360] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from symbio.kernels import casadi_functions, kernel_package
from symbio.model import load_model
from symbio.motion import load_motion, synthetic_trajectory
from symbio.optimize import Cost, PseudoInverse, StaticOptimization, check_kkt
from symbio.solve import build_problem

CASES = [
    ("stress p=1", Cost("stress", 1)),
    ("stress p=2", Cost("stress", 2)),
    ("stress p=3", Cost("stress", 3)),
    ("force p=2", Cost("force", 2)),
    ("power p=2", Cost("power", 2)),
    ("relative p=2", Cost("relative", 2)),
    ("minmax", Cost("minmax")),
]


def timed(fn, repeat: int):
    t0 = time.perf_counter()
    out = fn()
    first = time.perf_counter() - t0
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, first, best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=360)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--kkt", action="store_true", help="also run check_kkt on every result")
    ap.add_argument("--sqp", action="store_true", help="add per-frame p=3 with sqpmethod")
    args = ap.parse_args()
    model = load_model("upper_limb")
    if args.frames == 360:  # the paper's K = 90 samples refit on 360 points
        traj = load_motion(model, "synthetic")
    else:
        traj = synthetic_trajectory(model, frames=args.frames)
    problems = {}
    for name, coords in (("joint", "absolute_angles"), ("natural", "natural")):
        pkg = kernel_package(model, (coords,))
        problems[name] = build_problem(
            model, traj, coords, pkg.load("auto"), functions=casadi_functions(pkg)
        )
    joint, natural = problems["joint"], problems["natural"]
    K = len(traj)
    print(f"SYNTHETIC task: {K} frames; joint form 2 dof × 8 muscles; natural form 6 coords, "
          f"4 constraints; best of {args.repeat} (first call incl. solver build)\n")
    head = (f"{'cost':14s} {'problem':8s} {'form':10s} {'solver':22s} {'frames/s':>10s} "
            f"{'ms':>8s} {'first ms':>9s} {'optimal':>8s} {'max resid':>10s}")
    if args.kkt:
        head += f" {'KKT max':>9s}"
    print(head)
    print("-" * len(head))
    cases = list(CASES)
    results: dict[str, float] = {}
    for label, cost in cases:
        for pname, pb in (("joint", joint), ("natural", natural)):
            forms = [("per_frame", "auto"), ("trajectory", "auto")]
            if args.sqp and cost.p == 3:
                forms.append(("per_frame", "sqpmethod"))
            for form, solver in forms:
                so = StaticOptimization(cost, form=form, solver=solver)
                sol, first, best = timed(lambda so=so, pb=pb: so.solve(pb), args.repeat)
                line = (f"{label:14s} {pname:8s} {form:10s} {sol.solver[:22]:22s} "
                        f"{K / best:10.0f} {best * 1e3:8.1f} {first * 1e3:9.1f} "
                        f"{int(sol.optimal.sum()):>5d}/{K:<3d}"
                        f"{np.nanmax(sol.residual):10.1e}")
                if args.kkt:
                    rep = check_kkt(pb, cost, sol, tol=1e-6)
                    line += f" {np.nanmax(rep.max_violation):9.1e}"
                print(line, flush=True)
                results[f"{label}|{pname}|{form}|{solver}|frames_per_s"] = round(K / best, 1)
    pi = PseudoInverse()
    sol, first, best = timed(lambda: pi.solve(joint), args.repeat)
    print(f"{'pseudoinverse':14s} {'joint':8s} {'per_frame':10s} {'numpy (eq. 25 + clip)':22s} "
          f"{K / best:10.0f} {best * 1e3:8.1f} {first * 1e3:9.1f} "
          f"{int(sol.optimal.sum()):>5d}/{K:<3d}{np.nanmax(sol.residual):10.1e}")
    qp = StaticOptimization(Cost("stress", 2)).solve(joint)
    same = np.all(np.abs(sol.sigma - qp.sigma) <= 1e-7 * joint.sigma_max, axis=1)
    print(f"\npseudoinverse == QP p=2 (to 1e-7 σ_max) on {int(same.sum())}/{K} frames")
    results["pseudoinverse|joint|per_frame|frames_per_s"] = round(K / best, 1)
    results["pseudoinverse_equals_qp_frames"] = int(same.sum())
    print(json.dumps({"benchmark": "optimize_speed", "frames": K, **results}))


if __name__ == "__main__":
    main()
