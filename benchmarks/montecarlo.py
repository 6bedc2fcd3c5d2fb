"""Monte Carlo benchmark: 1,000 samples × 360 frames, stress cost p = 2 (target < 60 s).

python benchmarks/montecarlo.py [--samples N] [--workers W]
"""

from __future__ import annotations

import argparse
import json
import time

from symbio.model import load_model
from symbio.optimize import Cost
from symbio.studies.montecarlo import montecarlo_study


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    model = load_model("upper_limb")
    t0 = time.perf_counter()
    res = montecarlo_study(
        model, "synthetic", n_samples=args.samples, cost=Cost("stress", 2), workers=args.workers
    )
    wall = time.perf_counter() - t0
    K = res.bands.shape[1]
    print(f"{args.samples} samples x {K} frames, p = 2, workers {args.workers}: {wall:.1f} s wall")
    print("target < 60 s:", "met" if wall < 60 else "NOT met")
    print("top of the ranking:", ", ".join(f"{n} {s:.3f}" for n, s in res.ranking[:5]))
    print(
        json.dumps(
            {
                "benchmark": "montecarlo",
                "samples": args.samples,
                "frames": K,
                "workers": args.workers,
                "wall_seconds": round(wall, 2),
            }
        )
    )


if __name__ == "__main__":
    main()
