"""The emitted CasADi functions inside one's own optimization: the p = 2 stress problem of
one frame (seed 004 eq. 20: min Σ σ², B σ = τ, σ_min ≤ σ ≤ σ_max) written with
casadi.Opti around the package's ``absolute_angles_static_terms`` function and solved
with IPOPT — the same optimum symbio's own solver finds."""

import casadi as ca
import numpy as np

from symbio.kernels import kernel_package
from symbio.model import load_model
from symbio.motion import load_motion

model = load_model("upper_limb")
traj = load_motion(model, "synthetic")
package = kernel_package(model, ("absolute_angles",))
static_terms = package.load("casadi")["absolute_angles_static_terms"]
k = 100  # a frame of the motion
q, qd, qdd = traj.phi[k], traj.phi_d[k], traj.phi_dd[k]
s = np.concatenate([traj.r_S[k], traj.r_S_d[k], traj.r_S_dd[k]])
out = static_terms(q=q, qd=qd, qdd=qdd, s=s, params=package.DEFAULT_PARAMETERS)
tau, B = out["tau"], out["B"]  # τ = M q̈ + d − f_g and B (per unit stress)

opti = ca.Opti()
sigma = opti.variable(len(model.muscles))
lo = [m.stress_min for m in model.muscles]
hi = [m.stress_max for m in model.muscles]
scale = max(hi)
opti.minimize(ca.sumsqr(sigma / scale))
opti.subject_to(B @ sigma == tau)
opti.subject_to(opti.bounded(np.array(lo), sigma, np.array(hi)))
opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-12})
sigma_opt = opti.solve().value(sigma)
print("frame", k, "sigma [Pa]:", " ".join(f"{v:.6e}" for v in sigma_opt))
