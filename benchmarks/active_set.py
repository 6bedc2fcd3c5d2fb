"""The p = 2 solver near its limit (issue 13): the C active set per frame against the KKT
lower bound of the same frames, in joint and natural coordinates, on the SYNTHETIC task of
the bundled upper limb (the problems ``symbio solve`` builds from its kernels), the 360
frames repeated to ``--frames``.

Per frame, best of ``--repeat``:

- **C active set**: every frame from an empty active set, as ``StaticOptimization`` runs it;
- **KKT lower bound**: the same C code started at each frame's optimal active set — one KKT
  solve and its certificate, which any active-set method needs at least;
- **NumPy active set**: the batched NumPy version of the same method (the one used before);
- **whole solve**: ``StaticOptimization(Cost("stress", 2)).solve`` — standard form, solver,
  verification of every frame on the unscaled data and the Solution.

Every frame of the whole solve is then checked by the independent KKT check
(``check_kkt``). Prints a table and, last, one JSON line.

    python benchmarks/active_set.py [--frames 100000] [--repeat 5]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from symbio.kernels import kernel_package
from symbio.model import load_model
from symbio.motion import load_motion
from symbio.optimize import Cost, StaticOptimization, check_kkt
from symbio.optimize import backends as bk
from symbio.optimize._standard import standardize
from symbio.optimize.backends.c_active_set import c_active_set
from symbio.solve import build_problem


def best_of(fn, repeat: int) -> float:
    fn()
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    model = load_model("upper_limb")
    traj = load_motion(model, "synthetic")
    cost = Cost("stress", 2)
    print(f"SYNTHETIC task (360 frames) repeated to {args.frames} frames; stress p = 2; "
          f"best of {args.repeat}; {platform.processor() or platform.machine()}\n")
    head = (f"{'problem':8s} {'nz':>3s} {'rows':>4s} {'C us/f':>8s} {'bound us/f':>10s} "
            f"{'ratio':>6s} {'iter mean':>9s} {'NumPy us/f':>10s} {'solve us/f':>10s} "
            f"{'C frames':>9s} {'KKT ok':>8s}")
    print(head)
    print("-" * len(head))
    out: dict = {}
    for name, coords in (("joint", "absolute_angles"), ("natural", "natural")):
        pkg = kernel_package(model, (coords,))
        base = build_problem(model, traj, coords, pkg.load("auto"))
        K = args.frames
        pb = base.subset(np.arange(K) % base.n_frames)
        data = bk.qp_data(standardize(pb, cost, None))
        z, ok, its = c_active_set(data, 1e-10)
        lo = np.isfinite(data.lbx) & (z <= data.lbx)
        hi = np.isfinite(data.ubx) & (z >= data.ubx) & ~lo
        t_c = best_of(lambda data=data: c_active_set(data, 1e-10), args.repeat)
        t_lb = best_of(lambda data=data, lo=lo, hi=hi: c_active_set(data, 1e-10,
                                                                  start=(lo, hi)), args.repeat)
        _, ok_lb, its_lb = c_active_set(data, 1e-10, start=(lo, hi))
        assert ok_lb.all() and its_lb.max() == 1
        n_np = min(K, 20_000)  # NumPy's batched version on a slice (its memory grows with K)
        sub = data.subset(np.arange(n_np))
        t_np = best_of(lambda sub=sub: bk.active_set_trajectory(sub, 1e-10), args.repeat) / n_np
        so = StaticOptimization(cost)
        t_solve = best_of(lambda so=so, pb=pb: so.solve(pb), args.repeat)
        sol = so.solve(pb)
        rep = check_kkt(pb, cost, sol, tol=1e-6)
        row = {
            "nz": data.nz, "rows": data.rows, "c_us": t_c / K * 1e6, "bound_us": t_lb / K * 1e6,
            "ratio": t_c / t_lb, "iterations_mean": float(its.mean()),
            "numpy_us": t_np * 1e6, "solve_us": t_solve / K * 1e6,
            "c_frames": sol.info["active_set_frames"]["c"], "kkt_ok": int(rep.ok.sum()),
            "optimal": int(sol.optimal.sum()),
        }
        out[name] = row
        print(f"{name:8s} {row['nz']:3d} {row['rows']:4d} {row['c_us']:8.3f} "
              f"{row['bound_us']:10.3f} {row['ratio']:6.2f} {row['iterations_mean']:9.2f} "
              f"{row['numpy_us']:10.2f} {row['solve_us']:10.2f} {row['c_frames']:9d} "
              f"{row['kkt_ok']:8d}", flush=True)
    print("\nratio = C active set / KKT lower bound (target <= 10); C frames = frames the C "
          "active set certified; KKT ok = frames passing check_kkt (of "
          f"{args.frames})")
    print(json.dumps({"benchmark": "active_set", "frames": args.frames, **out}))


if __name__ == "__main__":
    main()
