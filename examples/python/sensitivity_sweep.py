"""A sensitivity sweep of one model constant through the kernels' runtime parameters:
the forearm's mass S2_m from 80 % to 120 %, solved on the synthetic flexion task without
recompiling anything (the kernels take the constants as their ``params`` argument)."""

import numpy as np

from symbio.kernels import kernel_package
from symbio.model import load_model
from symbio.motion import load_motion
from symbio.optimize import Cost, StaticOptimization
from symbio.solve import build_problem

model = load_model("upper_limb")
traj = load_motion(model, "synthetic")
package = kernel_package(model, ("absolute_angles",))  # compiled once, then cached
kernels = package.load("auto")  # C if a compiler is there, else NumPy
for scale in (0.8, 0.9, 1.0, 1.1, 1.2):
    mass = scale * package.DEFAULT_PARAMETERS[package.PARAMETERS.index("S2_m")]
    params = package.parameters(S2_m=mass)
    problem = build_problem(model, traj, "absolute_angles", kernels, params=params)
    sol = StaticOptimization(Cost("stress", 2)).solve(problem)
    peak = np.nanmax(sol.force, axis=0)
    print(f"S2_m {mass:.2f} kg: peak m4 {peak[3]:.3f} N, peak m8 {peak[7]:.3f} N")
