"""Kernel benchmark: generation and compile time, and evaluation time per frame of the
emitted kernels (C batched, NumPy vectorized, CasADi mapped, SymPy lambdify), side by
side in the same run with Pinocchio's RNEA on the same chains.

    python benchmarks/kernels.py            # upper limb and chains of 2, 5, 10, 20
    python benchmarks/kernels.py --quick    # fewer frames and repetitions

Prints a Markdown table (kept in BENCHMARKS.md). Per-frame times are the best of
several repetitions divided by the number of frames.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symbio.codegen import compile_model  # noqa: E402
from symbio.formulations import derive  # noqa: E402
from symbio.kernels import import_package as _import  # noqa: E402
from symbio.model import load_model  # noqa: E402
from symbio.model.library import planar_chain  # noqa: E402

P = ctypes.POINTER(ctypes.c_double)


def import_package(path: Path):
    return _import(path, fresh=True)


def best_of(fn, reps: int) -> float:
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def states(pkg, name: str, n: int, rng) -> list[np.ndarray]:
    spec = next(f for f in pkg.MANIFEST["functions"] if f["name"] == name)
    return [
        np.ascontiguousarray(rng.uniform(0.0, 1.0, (n, a["size"])))
        for a in spec["args"]
        if a["name"] != "params"
    ]


def time_c(pkg, kern, name: str, n: int, reps: int, rng) -> float:
    fn, spec = kern.raw(name)
    ins = states(pkg, name, n, rng)
    params = np.ascontiguousarray(pkg.DEFAULT_PARAMETERS)
    outs = [np.empty((n, *o["shape"])) for o in spec["outputs"]]
    ptrs = [x.ctypes.data_as(P) for x in ins] + [params.ctypes.data_as(P)]
    optrs = [o.ctypes.data_as(P) for o in outs]
    return best_of(lambda: fn(n, *ptrs, 0, *optrs), reps) / n


def time_numpy(pkg, name: str, n: int, reps: int, rng) -> float:
    f = getattr(pkg.load("numpy"), name)
    ins = states(pkg, name, n, rng)
    return best_of(lambda: f(*ins), reps) / n


def time_casadi(pkg, name: str, n: int, reps: int, rng) -> float:
    F = pkg.load("casadi")[name].map(n)
    ins = [a.T.copy() for a in states(pkg, name, n, rng)]
    params = pkg.DEFAULT_PARAMETERS
    return best_of(lambda: F(*ins, params), reps) / n


def time_lambdify(model, n: int, rng) -> float:
    """SymPy lambdify of M̄q̈ + d̄ − f̄_g (CSE'd by lambdify), frame by frame."""
    eq = derive(model, "absolute_angles")
    args = list(eq.q) + list(eq.qd) + list(eq.qdd) + list(eq.support.rdd)
    args += eq.symbols.parameters.symbols
    f = sp.lambdify(args, eq.inverse_dynamics(), modules="numpy", cse=True)
    p = eq.symbols.parameters.values
    k = model.dof
    x = rng.uniform(0, 1, (n, 3 * k + 2))
    t0 = time.perf_counter()
    for i in range(n):
        f(*x[i], *p)
    return (time.perf_counter() - t0) / n


def time_pinocchio(model, n: int, reps: int, rng) -> tuple[float, float]:
    """RNEA per frame from a Python loop, and the same minus the per-call overhead of the
    bindings (estimated with a one-joint model)."""
    import pinocchio as pin

    from tests.formulations.pinocchio_reference import pinocchio_model

    pm, _ = pinocchio_model(model)
    data = pm.createData()
    q = rng.uniform(0, 1, (n, pm.nq))
    v = rng.normal(size=(n, pm.nv))
    a = rng.normal(size=(n, pm.nv))

    def run(m, d, q, v, a):
        for i in range(len(q)):
            pin.rnea(m, d, q[i], v[i], a[i])

    t = best_of(lambda: run(pm, data, q, v, a), reps) / n
    one = pin.Model()
    one.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x")
    d1 = one.createData()
    q1, v1 = np.zeros((n, 1)), np.zeros((n, 1))
    overhead = best_of(lambda: run(one, d1, q1, v1, v1), reps) / n
    return t, max(t - overhead, 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--chains", default="2,5,10,20")
    args = ap.parse_args()
    n_frames = 2000 if args.quick else 20000
    reps = 3 if args.quick else 7
    rng = np.random.default_rng(0)
    models = [("upper_limb", load_model("upper_limb"))]
    models += [(f"chain{n}", planar_chain(n, 3, seed=n)) for n in map(int, args.chains.split(","))]
    ns = 1e9
    print(
        f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )
    print(f"frames per timing: {n_frames}; best of {reps}; times in ns per frame\n")
    head = (
        "| model | dof | muscles | generate s | C compile s | ID ops (CSE) | "
        "C ID | C ID+B̄ | NumPy ID | CasADi ID | lambdify ID | Pinocchio RNEA (loop) | "
        "RNEA − binding overhead | C ID / RNEA−overhead |"
    )
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    results: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, model in models:
            t0 = time.perf_counter()
            rep = compile_model(
                model,
                Path(tmp) / name,
                coords=["absolute_angles"],
                targets=["c", "python", "casadi"],
                build_c=False,
            )
            gen = time.perf_counter() - t0
            pkg = import_package(Path(tmp) / name)
            t0 = time.perf_counter()
            kern = pkg.load("c")
            cc = time.perf_counter() - t0
            ops = next(k for k in rep.kernels if k.name == "absolute_angles_inverse_dynamics")
            c_id = time_c(pkg, kern, "absolute_angles_inverse_dynamics", n_frames, reps, rng)
            c_st = time_c(pkg, kern, "absolute_angles_static_terms", n_frames, reps, rng)
            np_id = time_numpy(pkg, "absolute_angles_inverse_dynamics", n_frames, reps, rng)
            ca_id = time_casadi(pkg, "absolute_angles_inverse_dynamics", n_frames, reps, rng)
            la_id = time_lambdify(model, min(n_frames, 2000), rng)
            pin_t, pin_core = time_pinocchio(model, min(n_frames, 5000), reps, rng)
            ratio = c_id / pin_core if pin_core > 0 else float("nan")
            print(
                f"| {name} | {model.dof} | {len(model.muscles)} | {gen:.1f} | {cc:.1f} | "
                f"{ops.op_count} ({ops.op_count_cse}) | {c_id * ns:.0f} | {c_st * ns:.0f} | "
                f"{np_id * ns:.0f} | {ca_id * ns:.0f} | {la_id * ns:.0f} | "
                f"{pin_t * ns:.0f} | {pin_core * ns:.0f} | {ratio:.2f} |",
                flush=True,
            )
            results.update(
                {
                    f"{name}|generate_s": round(gen, 2),
                    f"{name}|c_compile_s": round(cc, 2),
                    f"{name}|c_id_ns": round(c_id * ns, 1),
                    f"{name}|c_id_b_ns": round(c_st * ns, 1),
                    f"{name}|rnea_minus_overhead_ns": round(pin_core * ns, 1),
                    f"{name}|c_id_over_rnea": round(ratio, 3),
                }
            )
    print(json.dumps({"benchmark": "kernels", "frames": n_frames, **results}))


if __name__ == "__main__":
    main()
