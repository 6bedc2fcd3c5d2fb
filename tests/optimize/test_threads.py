"""Solves from several threads at once: per-thread solvers, the serial numbers, no output."""

import threading

import numpy as np

from symbio.optimize import Cost, StaticOptimization
from tests.optimize.synthetic_arm import natural_from_joint

from ._problems import random_joint

CASES = [
    ("joint", Cost("stress", 2), "per_frame", "auto"),  # DAQP, mapped
    ("natural", Cost("stress", 2), "per_frame", "auto"),  # qpOASES, mapped (banner when built)
    ("joint", Cost("stress", 1), "per_frame", "auto"),  # HiGHS
    ("natural", Cost("stress", 2), "trajectory", "auto"),  # active set
    ("joint", Cost("stress", 3), "per_frame", "auto"),  # IPOPT loop
    ("joint", Cost("stress", 3), "per_frame", "sqpmethod"),  # qpOASES subproblems
]


def _solve_all(pbs, out, i):
    out[i] = [StaticOptimization(c, form=f, solver=s).solve(pbs[p]) for p, c, f, s in CASES]


def test_concurrent_solves_match_serial_and_print_nothing(capfd):
    pb, _ = random_joint(np.random.default_rng(70), K=15, n=2, m=5)
    pbs = {"joint": pb, "natural": natural_from_joint(pb)}
    ref: dict = {}
    first = threading.Thread(target=_solve_all, args=(pbs, ref, 0))  # fresh solvers, alone
    first.start()
    first.join()
    got: dict = {}
    threads = [threading.Thread(target=_solve_all, args=(pbs, got, i)) for i in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    out, _ = capfd.readouterr()
    assert out == ""  # qpOASES banners silenced while building, solves silent by options
    assert sorted(got) == [0, 1, 2]
    for sols in got.values():
        for a, b in zip(ref[0], sols, strict=True):
            assert a.solver == b.solver and a.status.tolist() == b.status.tolist()
            np.testing.assert_array_equal(a.sigma, b.sigma)
