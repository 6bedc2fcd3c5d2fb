"""symbio's emitted C inverse dynamics against Pinocchio's RNEA, both in compiled code (issue 13).

For the upper limb and planar chains, this script compiles one C++ program per model that
links symbio's emitted ``kernels.c`` (joint angles, the batched entry point, gcc -O2 as
symbio builds it) and Pinocchio's C++ RNEA (headers from the ``pin`` wheel, Eigen from
CasADi's, -O3 -DNDEBUG, the flags Pinocchio recommends), builds the Pinocchio model in C++
from the symbio model with the mapping of ``tests/formulations/pinocchio_reference.py``
(a prismatic x and y support, a revolute-Z joint per segment, inertias and points as
there), and times, on the same random states (fixed seed), both over ``--frames`` frames,
best of ``--repeat``. The program also reports the largest difference of the two τ (they
must agree: the same inverse dynamics). Prints a table and, last, one JSON line.

    python benchmarks/pinocchio_cpp.py [--chains 2,5,10,20,40] [--frames 20000] [--repeat 7]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from symbio.codegen import compile_model  # noqa: E402
from symbio.model import Model, load_model  # noqa: E402
from symbio.model.library import planar_chain  # noqa: E402
from symbio.model.names import identifier  # noqa: E402

PROGRAM = r"""
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include "kernels.h"

using namespace pinocchio;

static Model build() {
  Model m;
  JointIndex jx = m.addJoint(0, JointModelPX(), SE3::Identity(), "support_x");
  JointIndex jy = m.addJoint(jx, JointModelPY(), SE3::Identity(), "support_y");
  std::vector<JointIndex> body;
  body.push_back(jy);
@JOINTS@
  m.gravity = Motion(Eigen::Vector3d(0.0, -@GRAVITY@, 0.0), Eigen::Vector3d::Zero());
  return m;
}

int main(int argc, char **argv) {
  const long n = std::atol(argv[1]);
  const int reps = std::atoi(argv[2]);
  const int dof = @DOF@;
  Model model = build();
  Data data(model);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.2, 1.2), w(-2.0, 2.0);
  std::vector<double> q(n * dof), qd(n * dof), qdd(n * dof), s(n * 6, 0.0);
  for (long i = 0; i < n * dof; ++i) { q[i] = u(rng); qd[i] = w(rng); qdd[i] = w(rng); }
  std::vector<double> tau_s(n * dof), tau_p(n * dof);
  std::vector<Eigen::VectorXd> Q(n), V(n), A(n);
  for (long k = 0; k < n; ++k) {
    Q[k] = Eigen::VectorXd::Zero(dof + 2); V[k] = Q[k]; A[k] = Q[k];
    for (int j = 0; j < dof; ++j) {
      Q[k][2 + j] = q[k * dof + j]; V[k][2 + j] = qd[k * dof + j];
      A[k][2 + j] = qdd[k * dof + j];
    }
  }
  double best_s = 1e300, best_p = 1e300;
  for (int r = 0; r < reps; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    @PREFIX@_joint_angles_inverse_dynamics_batch(n, q.data(), qd.data(), qdd.data(), s.data(),
        @PREFIX@_default_params, 0, tau_s.data());
    auto t1 = std::chrono::steady_clock::now();
    for (long k = 0; k < n; ++k) {
      const Eigen::VectorXd &tau = rnea(model, data, Q[k], V[k], A[k]);
      for (int j = 0; j < dof; ++j) tau_p[k * dof + j] = tau[2 + j];
    }
    auto t2 = std::chrono::steady_clock::now();
    best_s = std::fmin(best_s, std::chrono::duration<double>(t1 - t0).count());
    best_p = std::fmin(best_p, std::chrono::duration<double>(t2 - t1).count());
  }
  double diff = 0.0, scale = 0.0;
  for (long i = 0; i < n * dof; ++i) {
    diff = std::fmax(diff, std::fabs(tau_s[i] - tau_p[i]));
    scale = std::fmax(scale, std::fabs(tau_p[i]));
  }
  std::printf("%.6e %.6e %.3e %.3e\n", best_s / n, best_p / n, diff, scale);
  return 0;
}
"""


def _vec(x: float, y: float) -> str:
    return f"Eigen::Vector3d({x!r}, {y!r}, 0.0)"


def joints_cpp(model: Model) -> str:
    """The C++ that adds the model's joints and bodies to the Pinocchio model ``m`` (the
    mapping of tests/formulations/pinocchio_reference.py: a local point (ξ, η) is (η, −ξ)),
    each body's joint index kept in ``body`` by segment order (0: the support)."""
    index = {model.support.name: 0}
    lines = []
    for i, seg in enumerate(model.segments, start=1):
        j = model.parent_joint(seg.name)
        parent = index[j.parent]
        if j.parent == model.support.name:
            at = _vec(j.at[0], j.at[1])  # support points are global offsets
        else:
            at = _vec(j.at[1], -j.at[0])
        xi, eta = seg.com
        lines.append(
            f"  body.push_back(m.addJoint(body[{parent}], JointModelRZ(), "
            f"SE3(Eigen::Matrix3d::Identity(), {at}), \"j{i}\"));\n"
            f"  m.appendBodyToJoint(body[{i}], Inertia({seg.mass!r}, {_vec(eta, -xi)}, "
            f"Eigen::Vector3d({seg.inertia / 2!r}, {seg.inertia / 2!r}, {seg.inertia!r})"
            ".asDiagonal()), SE3::Identity());"
        )
        index[seg.name] = i
    for p in model.point_masses:
        lines.append(
            f"  m.appendBodyToJoint(body[{index[p.body]}], Inertia({p.mass!r}, "
            f"{_vec(p.at[1], -p.at[0])}, Eigen::Matrix3d::Zero()), SE3::Identity());"
        )
    return "\n".join(lines)


def include_dirs() -> list[str]:
    site = Path(sysconfig.get_paths()["purelib"])
    eigen = site / "casadi" / "include" / "eigen3"
    return [str(site / "cmeel.prefix" / "include"), str(eigen)]


def run_model(name: str, model: Model, work: Path, frames: int, repeat: int) -> dict:
    pkg = work / name
    compile_model(model, pkg, ("joint_angles",), ("c",), build_c=False)
    prefix = identifier(model.name)
    src = (PROGRAM.replace("@JOINTS@", joints_cpp(model))
           .replace("@GRAVITY@", repr(float(model.gravity)))
           .replace("@DOF@", str(model.dof)).replace("@PREFIX@", prefix))
    (pkg / "bench.cpp").write_text(src)
    obj = pkg / "kernels.o"
    subprocess.run(["gcc", "-O2", "-c", "-fPIC", str(pkg / "kernels.c"), "-o", str(obj)],
                   check=True)
    exe = pkg / "bench"
    # header-only Pinocchio, with the definitions its CMake targets export
    flags = ["-O3", "-DNDEBUG", "-std=c++17", "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
             "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
             "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
    cmd = ["g++", *flags, *[f"-I{d}" for d in include_dirs()], f"-I{pkg}",
           str(pkg / "bench.cpp"), str(obj), "-o", str(exe), "-lm"]
    subprocess.run(cmd, check=True)
    out = subprocess.run([str(exe), str(frames), str(repeat)], capture_output=True,
                         text=True, check=True).stdout.split()
    t_s, t_p, diff, scale = map(float, out)
    return {"model": name, "dof": model.dof, "symbio_c_ns": t_s * 1e9,
            "pinocchio_rnea_ns": t_p * 1e9, "ratio": t_s / t_p,
            "max_tau_difference": diff, "tau_scale": scale}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--chains", default="2,5,10,20,40")
    ap.add_argument("--frames", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    models = [("upper_limb", load_model("upper_limb"))]
    models += [(f"chain{n}", planar_chain(n, 3, seed=n)) for n in map(int, args.chains.split(","))]
    work = Path(tempfile.mkdtemp(prefix="symbio-pin-cpp-"))
    rows = []
    for name, model in models:
        rows.append(run_model(name, model, work, args.frames, args.repeat))
        print(f"  {name}: done", file=sys.stderr, flush=True)
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"{args.frames} frames, best of {args.repeat}; ns per frame")
    print(f"\n{'model':12s} {'dof':>4s} {'symbio C ID':>12s} {'Pinocchio RNEA':>15s} "
          f"{'ratio':>7s} {'max |Δτ|':>10s} {'|τ| max':>10s}")
    print("-" * 76)
    for r in rows:
        print(f"{r['model']:12s} {r['dof']:4d} {r['symbio_c_ns']:12.1f} "
              f"{r['pinocchio_rnea_ns']:15.1f} {r['ratio']:7.3f} "
              f"{r['max_tau_difference']:10.2e} {r['tau_scale']:10.2e}")
    print(json.dumps({"benchmark": "pinocchio_cpp", "frames": args.frames, "rows": rows}))


if __name__ == "__main__":
    main()
