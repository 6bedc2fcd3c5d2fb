"""CasADi solvers for the standard form (see ``_standard``), built once and cached.

Three problem classes, each in a per-frame and a trajectory (block-diagonal) variant:

* LP (p = 1, min–max): a bounded-variable simplex method per frame in C — :mod:`.c_simplex`
  —, ``casadi.conic`` with HiGHS for the frames it leaves and when asked — :mod:`.conic`;
* QP (p = 2): a primal–dual active-set method per frame in C (built from ``active_set.c``
  on first use; no CasADi) and vectorized in NumPy for the frames C leaves, then for
  the frames neither certifies ``casadi.conic`` per frame (DAQP, qpOASES: :mod:`.conic`) or, for
  the trajectory, ``ipqp`` + an exact polish — :mod:`.active_set`;
* NLP (other p): Newton steps, each an exact QP by the active-set method — :mod:`.newton`;
  IPOPT or sqpmethod through ``casadi.nlpsol`` — :mod:`.nlp` — for the frames it leaves
  and when asked for.

The LP/QP builders take the kernels' numbers (matrices per frame); the NLP builders take the
emitted CasADi functions of the formulation when the problem has a symbolic source, else
the numbers (:mod:`.nlp` says why).

Every builder returns plain numbers; success flags are ``None`` where the (batched) call
cannot report them — callers verify every frame on the original data anyway.

Solvers are cached per thread and solves take no lock and print nothing; constructions are
serialized and, for qpOASES-based solvers, silenced (see :mod:`._casadi`).
"""

from symbio.optimize.backends import conic, nlp
from symbio.optimize.backends.active_set import (
    active_set,
    active_set_trajectory,
    ipqp_polished_trajectory,
    polish,
)
from symbio.optimize.backends.c_simplex import INFEASIBLE as SIMPLEX_INFEASIBLE
from symbio.optimize.backends.c_simplex import OPTIMAL as SIMPLEX_OPTIMAL
from symbio.optimize.backends.c_simplex import c_simplex as simplex_lp
from symbio.optimize.backends.c_simplex import unavailable as c_simplex_unavailable
from symbio.optimize.backends.conic import (
    QP_PLUGINS,
    ConicData,
    conic_frames,
    conic_one,
    conic_trajectory,
    lp_data,
    lp_unpack,
    phase1_data,
    qp_data,
)
from symbio.optimize.backends.newton import newton_active_set
from symbio.optimize.backends.nlp import (
    NLP_PLUGINS,
    NlpData,
    SymbolicNlpData,
    nlp_data,
    nlp_frames,
    nlp_trajectory,
)

__all__ = [
    "SIMPLEX_INFEASIBLE",
    "SIMPLEX_OPTIMAL",
    "NLP_PLUGINS",
    "QP_PLUGINS",
    "ConicData",
    "NlpData",
    "SymbolicNlpData",
    "active_set",
    "active_set_trajectory",
    "c_simplex_unavailable",
    "conic_frames",
    "conic_one",
    "conic_trajectory",
    "discard",
    "ipqp_polished_trajectory",
    "lp_data",
    "lp_unpack",
    "newton_active_set",
    "nlp_data",
    "nlp_frames",
    "nlp_trajectory",
    "phase1_data",
    "polish",
    "qp_data",
    "simplex_lp",
]


def discard(plugin: str) -> None:
    """Forget this thread's cached per-frame solvers after a failure of ``plugin``: qpOASES
    hot-starts every call from the previous one and, once a QP has failed, keeps failing, so
    its instances are rebuilt (the conic ones always; sqpmethod's too for "sqpmethod")."""
    conic.discard()
    if plugin == "sqpmethod":  # its qpOASES subproblem solver behaves the same way
        nlp.discard()
