"""Derivation time (SymPy, no emission) per coordinate set, for the upper limb and planar
chains: the expression-swell check of DESIGN.md. Prints a Markdown table.

    python benchmarks/derivation.py [--chains 2,5,10]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symbio.codegen.printers import op_count  # noqa: E402
from symbio.formulations import derive, names  # noqa: E402
from symbio.model import load_model  # noqa: E402
from symbio.model.library import planar_chain  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--chains", default="2,5,10")
    args = ap.parse_args()
    sets = names()
    models = [("upper_limb", load_model("upper_limb"))]
    models += [(f"chain{n}", planar_chain(n, 3, seed=n)) for n in map(int, args.chains.split(","))]
    print("| model | " + " | ".join(f"{c} s (ops M, B)" for c in sets) + " | total s |")
    print("|---" * (len(sets) + 2) + "|")
    results: dict[str, float] = {}
    for name, model in models:
        cells, total = [], 0.0
        for c in sets:
            t0 = time.perf_counter()
            eq = derive(model, c)
            # the equations in full: the expanded forms the kernels do not need are made
            # on first access (symbio.formulations.base.Lazy)
            for field in ("mass_matrix", "velocity_terms", "gravity", "B", "reactions"):
                getattr(eq, field)
            dt = time.perf_counter() - t0
            total += dt
            # SymPy's count_ops of the trees, counted once per distinct subexpression
            ops_m, ops_b = op_count(list(eq.mass_matrix)), op_count(list(eq.B))
            cells.append(f"{dt:.2f} ({ops_m}, {ops_b})")
            results[f"{name}|{c}|seconds"] = round(dt, 3)
        print(f"| {name} | " + " | ".join(cells) + f" | {total:.2f} |", flush=True)
        results[f"{name}|total|seconds"] = round(total, 3)
    print(json.dumps({"benchmark": "derivation", **results}))


if __name__ == "__main__":
    main()
