"""Generation benchmark: derivation + CSE + emission (all three targets) and the C compile
of planar chains, per coordinate set, each run in a fresh process (SymPy's caches empty),
side by side in one run so that the ratios between the sets are measured together.

    python benchmarks/generation.py                      # 20-segment chain, three sets; 40 in φ
    python benchmarks/generation.py --chains 10 --repeat 1
    python benchmarks/generation.py --chains 20 --sets absolute_angles,natural

"generate" is ``compile_model(..., build_c=False)`` (derive, CSE, write the C, NumPy and
CasADi sources); "compile" is the C library's build (gcc -O2, as ``symbio compile`` builds
it). Ratios are to the absolute angles φ (the paper's joint coordinates) of the same chain.
Prints a Markdown table and, last, one JSON line.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SETS = ("absolute_angles", "joint_angles", "natural")


def one(n: int, coords: str) -> dict:
    """Generate and compile one chain in one set (in this process)."""
    from symbio.codegen import compile_model
    from symbio.codegen.emit import _build_library
    from symbio.model.library import planar_chain

    model = planar_chain(n)
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "pkg"
        t0 = time.perf_counter()
        report = compile_model(model, out, coords=(coords,), build_c=False)
        generate = time.perf_counter() - t0
        t0 = time.perf_counter()
        _build_library(out, json.loads((out / "manifest.json").read_text())["prefix"])
        build = time.perf_counter() - t0
        ops = sum(k.op_count_cse for k in report.kernels)
        lines = sum(1 for _ in (out / "kernels.c").open())
    return {"generate_s": generate, "compile_s": build, "ops_cse": ops, "c_lines": lines}


def measure(n: int, coords: str, repeat: int) -> dict:
    runs = []
    for _ in range(repeat):
        done = subprocess.run(
            [sys.executable, __file__, "--one", str(n), coords],
            capture_output=True, text=True, check=True,
        )
        runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
    out = {"chain": n, "set": coords, "ops_cse": runs[0]["ops_cse"],
           "c_lines": runs[0]["c_lines"]}
    for key in ("generate_s", "compile_s"):
        vals = [r[key] for r in runs]
        out[key] = min(vals)
        out[key.replace("_s", "_median_s")] = statistics.median(vals)
    totals = [r["generate_s"] + r["compile_s"] for r in runs]
    out["total_s"], out["total_median_s"] = min(totals), statistics.median(totals)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chains", default="20", help="comma-separated chain lengths (all sets)")
    ap.add_argument("--sets", default=",".join(SETS))
    ap.add_argument("--long", type=int, default=40,
                    help="a longer chain generated in absolute angles only (0: none)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--one", nargs=2, metavar=("N", "SET"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(int(args.one[0]), args.one[1])))
        return
    rows = []
    for n in [int(c) for c in args.chains.split(",") if c]:
        for coords in args.sets.split(","):
            rows.append(measure(n, coords, args.repeat))
            print(f"  measured chain{n} {coords}", file=sys.stderr, flush=True)
    if args.long:
        rows.append(measure(args.long, "absolute_angles", args.repeat))
    base = {r["chain"]: r for r in rows if r["set"] == "absolute_angles"}
    print(f"Machine: {platform.processor() or platform.machine()}, Python "
          f"{platform.python_version()}; best (median) of {args.repeat} fresh processes\n")
    print("| chain | set | ops after CSE | C lines | generate s | C compile s | total s "
          "| generate / φ | total / φ |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        b = base.get(r["chain"])
        r["generate_ratio"] = r["generate_s"] / b["generate_s"] if b else None
        r["total_ratio"] = r["total_s"] / b["total_s"] if b else None
        ratio = (f"{r['generate_ratio']:.2f} | {r['total_ratio']:.2f}" if b else "– | –")
        print(f"| {r['chain']} | {r['set']} | {r['ops_cse']} | {r['c_lines']} | "
              f"{r['generate_s']:.1f} ({r['generate_median_s']:.1f}) | "
              f"{r['compile_s']:.1f} ({r['compile_median_s']:.1f}) | "
              f"{r['total_s']:.1f} ({r['total_median_s']:.1f}) | {ratio} |")
    print(json.dumps({"benchmark": "generation", "repeat": args.repeat, "rows": rows}))


if __name__ == "__main__":
    main()
