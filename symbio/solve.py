"""Muscle forces from motion: the pipeline behind ``symbio solve``.

model → kernels (generated, C or NumPy) → motion (markers/angles → q, q̇, q̈ and x, ẋ, ẍ)
→ per-frame problem (20) or (21) → static optimization → σ, F and joint reactions.

>>> from symbio.model import load_model
>>> res = solve_motion(load_model("upper_limb"), "synthetic", cost="stress", p=2)
>>> res.force.shape[1], res.synthetic
(8, True)
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbio.atomic import replacing_file
from symbio.formulations import formulation
from symbio.kernels import casadi_functions, kernel_package
from symbio.model import Model
from symbio.model.text import one_line
from symbio.motion import Trajectory, load_motion
from symbio.optimize import (
    Cost,
    JointProblem,
    NaturalProblem,
    PseudoInverse,
    Solution,
    StaticOptimization,
    SymbolicEquations,
    SymbolicSource,
    problem_from_equations,
)

#: the costs by name: the separable costs and min–max (:class:`~symbio.optimize.Cost`), the
#: pseudoinverse (25) with the paper's one-way post-processing, and with release (exact)
COSTS = (
    "stress", "force", "power", "relative", "volume", "minmax", "pseudoinverse",
    "pseudoinverse_release",
)


def cost_method(cost: str | Cost | PseudoInverse, p: float = 2.0) -> Cost | PseudoInverse:
    """The method a cost names: a :class:`Cost` of kind ``cost`` and power ``p``, or the
    pseudoinverse (``"pseudoinverse"``: the paper's post-processing; ``"pseudoinverse_release"``:
    clipped muscles released, the p = 2 optimum). Objects are returned as they are.

    >>> cost_method("force", 1).label(), cost_method("pseudoinverse_release").release
    ('force p=1', True)
    """
    if isinstance(cost, (Cost, PseudoInverse)):
        return cost
    if cost not in COSTS:
        raise SolveError(f"cost must be one of {', '.join(COSTS)}, got {cost!r}")
    if cost.startswith("pseudoinverse"):
        return PseudoInverse(release=cost == "pseudoinverse_release")
    try:
        return Cost(cost, p)
    except ValueError as e:
        raise SolveError(str(e)) from None


def cost_label(method: Cost | PseudoInverse) -> str:
    """The name of a cost method as the outputs write it (``stress``, ``pseudoinverse``…)."""
    if isinstance(method, PseudoInverse):
        return "pseudoinverse_release" if method.release else "pseudoinverse"
    return method.kind + ("_regularized" if method.regularization else "")


class SolveError(ValueError):
    """A request :func:`solve_motion` cannot serve (unknown cost, a cost the coordinate
    set does not support): a bad value, not a failure of the pipeline."""


@dataclass
class MotionSolution:
    """Muscle stresses, forces and joint reactions for every frame of a motion."""

    model: str
    coords: str
    cost: str
    p: float
    time: np.ndarray
    muscle_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    sigma: np.ndarray  # (K, m) Pa, NaN where no solution
    force: np.ndarray  # (K, m) N
    reactions: dict[str, np.ndarray]  # joint → (K, 2) force on the child from the parent [N]
    status: np.ndarray  # (K,) "optimal" | "infeasible" | "failed"
    residual: np.ndarray  # (K,) ‖Bσ − τ‖∞ of the equations of motion
    solution: Solution
    synthetic: bool
    notes: str = ""
    problem: JointProblem | NaturalProblem | None = field(default=None, repr=False)

    def summary(self) -> str:
        n_ok = int(np.sum(self.status == "optimal"))
        lines = [
            f"{self.model}: {len(self.time)} frames, cost {self.cost} (p = {self.p:g}), "
            f"{self.coords} coordinates, solver {self.solution.solver}",
            f"  optimal {n_ok}, infeasible {int(np.sum(self.status == 'infeasible'))}, "
            f"failed {int(np.sum(self.status == 'failed'))}",
        ]
        if self.synthetic:
            lines.append("  motion: SYNTHETIC (stands in for the paper's unavailable recording)")
        if n_ok:
            peak = np.nanmax(self.force, axis=0)
            lines.append(
                "  peak forces [N]: "
                + ", ".join(f"{m} {f:.1f}" for m, f in zip(self.muscle_names, peak, strict=True))
            )
            for j, r in self.reactions.items():
                mag = np.hypot(r[:, 0], r[:, 1])
                lines.append(f"  peak reaction at {j}: {np.nanmax(mag):.1f} N")
        bad = np.flatnonzero(self.status != "optimal")
        if len(bad):
            lines.append(
                f"  frames without a solution: {', '.join(map(str, bad[:20]))}"
                + (" …" if len(bad) > 20 else "")
                + f" (max residual {np.nanmax(self.residual[bad]):.3g})"
            )
        return "\n".join(lines)

    def columns(self) -> dict[str, np.ndarray]:
        cols: dict[str, np.ndarray] = {}
        for i, m in enumerate(self.muscle_names):
            cols[f"sigma_{m}"] = self.sigma[:, i]
        for i, m in enumerate(self.muscle_names):
            cols[f"F_{m}"] = self.force[:, i]
        for j, r in self.reactions.items():
            cols[f"R_{j}_x"] = r[:, 0]
            cols[f"R_{j}_y"] = r[:, 1]
        cols["residual"] = self.residual
        return cols

    def header(self) -> list[str]:
        """The description of the run: comment lines of the CSV, notes of the .sto (each
        on one line, without tabs or control characters)."""
        lines = [
            f"symbio solve: model {self.model}, cost {self.cost}, p {self.p:g}, "
            f"coordinates {self.coords}, solver {self.solution.solver}",
            "units: time s, sigma Pa, F N, R N (force on the child from the parent, global "
            "x, y), residual of the equations of motion",
            *(
                [
                    "SYNTHETIC motion: stands in for the recorded motion of seed 004, which is "
                    "not available"
                ]
                if self.synthetic
                else []
            ),
            *(self.notes.splitlines() if self.notes else []),
        ]
        return [text for text in map(one_line, lines) if text]

    def to_csv(self, path: str | Path) -> None:
        """Write time, status, σ and F per muscle, reactions and residual (SI) as CSV,
        with '#' comment lines describing the run."""
        cols = self.columns()
        with replacing_file(path, "w", newline="") as fh:  # whole or not at all
            for line in self.header():
                fh.write(f"# {line}\n")
            w = csv.writer(fh)
            w.writerow(["time", "status", *cols])
            K = len(self.time)
            # the numbers as Python floats, row by row (repr: the shortest exact form)
            table = (np.column_stack([np.asarray(c, float) for c in cols.values()]).tolist()
                     if cols else [[] for _ in range(K)])
            times = np.asarray(self.time, float).tolist()
            for t, status, row in zip(times, self.status, table, strict=True):
                w.writerow([f"{t:.6f}", status, *map(repr, row)])

    def to_sto(self, path: str | Path) -> None:
        """Write the same columns as an OpenSim storage file (status as a number:
        0 optimal, 1 infeasible, 2 failed)."""
        from symbio.motion import write_sto

        code = {"optimal": 0.0, "infeasible": 1.0, "failed": 2.0}
        cols = {"status": np.array([code.get(s, 2.0) for s in self.status]), **self.columns()}
        write_sto(
            path,
            self.time,
            cols,
            in_degrees=False,
            name=f"{self.model}_static_optimization",
            linear=tuple(cols),
            notes="; ".join(self.header()),
            synthetic=self.synthetic,
            source="symbio solve",
        )

    def save(self, path: str | Path) -> None:
        """CSV or .sto by extension."""
        if str(path).lower().endswith((".sto", ".mot")):
            self.to_sto(path)
        else:
            self.to_csv(path)


def build_problem(
    model: Model, traj: Trajectory, coords, kernels, params=None, *, functions=None,
    **muscle_data,
):
    """The per-frame static-optimization problem (eq. 20, or 21 with multipliers) of a
    coordinate set (a name, alias or :class:`~symbio.formulations.Formulation`), from its
    kernels and the trajectory; ``params`` (k,) or (K, k) replaces the parameter defaults,
    ``muscle_data`` (``pcsa``, ``sigma_min``, ``sigma_max``) the model's muscle data.

    ``functions``: the same package's CasADi functions (:func:`symbio.kernels.
    casadi_functions`, or the mapping its ``load("casadi")`` gives, then with ``params``)
    — attached to the problem as its symbolic source, from which the NLPs are built
    (:mod:`symbio.optimize.backends.nlp`); without them the problem holds numbers only."""
    form = formulation(coords, model)
    eqs = form.frame_equations(kernels, traj, params=params)
    v = form.shortening_velocities(kernels, traj, params=params)
    source = None
    if functions is not None:
        source = _symbolic_source(form, traj, functions, params, eqs.constrained)
    return problem_from_equations(
        eqs, model, velocity=v, time=traj.t, source=source, **muscle_data
    )


def _symbolic_source(
    form, traj: Trajectory, functions, params, constrained: bool
) -> SymbolicSource:
    """The symbolic source of ``form``'s problem on ``traj``: its equations from the
    CasADi ``functions`` of a kernel package (with multipliers when ``constrained``),
    with every frame's arguments (``params`` (k,) or (K, k), by default the package's
    defaults)."""
    if params is None:
        params = getattr(functions, "default_parameters", None)
        if params is None:
            raise ValueError("give params with a plain mapping of CasADi functions (use "
                             "symbio.kernels.casadi_functions for the package's defaults)")
    args = form.kernel_arguments(traj)
    args["params"] = np.asarray(params, dtype=float)
    sizes = tuple(args[n].shape[-1] for n in ("q", "qd", "qdd", "s", "params"))
    token = getattr(functions, "token", None) or id(functions)
    eqs = SymbolicEquations(
        equations=form.symbolic_equations(functions),
        velocities=form.symbolic_velocities(functions),
        sizes=sizes,
        constrained=constrained,
        key=(form.name, token),
        label=f"{form.name}_static_terms (CasADi)",
    )
    return SymbolicSource(eqs, args)


def solve_motion(
    model: Model,
    motion: str | Path | Trajectory = "synthetic",
    *,
    cost: str | Cost | PseudoInverse = "stress",
    p: float = 2.0,
    coords: str = "absolute_angles",
    form: str = "per_frame",
    reserve: float | None = None,
    progress: bool = False,
    backend: str = "auto",
    kernels_dir: str | Path | None = None,
    **motion_options,
) -> MotionSolution:
    """Solve the muscle forces of ``motion`` (a file, ``"synthetic"``, or a
    :class:`~symbio.motion.Trajectory`) in coordinate set ``coords`` with the given cost
    (eqs. 22–24, relative, min–max, or the pseudoinverse of eq. 25). ``kernels_dir`` names
    a kernel package to use (as ``symbio compile`` wrote it); by default one is found or
    compiled (:mod:`symbio.kernels`)."""
    fm = formulation(coords, model)
    method = cost_method(cost, p)
    traj = (
        motion.for_model(model)
        if isinstance(motion, Trajectory)
        else load_motion(model, motion, **motion_options)
    )
    package = kernel_package(model, (fm.name,), kernels_dir=kernels_dir)
    kernels = package.load(backend)
    problem = build_problem(model, traj, fm, kernels, functions=casadi_functions(package))
    if isinstance(method, PseudoInverse):
        if not isinstance(problem, JointProblem):
            raise SolveError(
                f"the pseudoinverse method (eq. 25) solves B σ = τ; the static-optimization "
                f"equations of {fm.name} coordinates carry multipliers (use a set of minimal "
                "coordinates)"
            )
        sol = method.solve(problem)
        p = 2.0
    else:
        sol = StaticOptimization(
            method, form=form, reserve=reserve, progress=progress
        ).solve(problem)
        p = method.p
    bad = sol.status != "optimal"
    reactions = fm.reactions(
        kernels,
        traj,
        np.nan_to_num(sol.sigma),
        None if sol.lambda_hat is None else np.nan_to_num(sol.lambda_hat),
    )
    reactions = {j: np.where(bad[:, None], np.nan, r) for j, r in reactions.items()}
    return MotionSolution(
        model=model.name,
        coords=fm.name,
        cost=cost_label(method),
        p=float(p),
        time=traj.t,
        muscle_names=tuple(m.name for m in model.muscles),
        joint_names=tuple(j.name for j in model.joints),
        sigma=sol.sigma,
        force=sol.force,
        reactions=reactions,
        status=sol.status,
        residual=sol.residual,
        solution=sol,
        synthetic=bool(traj.synthetic),
        notes=getattr(traj, "notes", "") or "",
        problem=problem,
    )
