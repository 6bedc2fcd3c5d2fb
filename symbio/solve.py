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
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from symbio.atomic import replacing_file, write_text
from symbio.formulations import formulation
from symbio.kernels import casadi_functions, kernel_package
from symbio.model import Model, content_hash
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


#: the result formats by extension (``-o``): CSV (with a JSON sidecar) and OpenSim storage
RESULT_SUFFIXES = (".csv", ".sto")


@dataclass
class MotionSolution:
    """Muscle stresses, forces and joint reactions for every frame of a motion.

    ``theta`` holds the joint angles of the motion [rad] (``joint_names``), ``reserve``
    the reserve actuators' values per equation row (``coordinate_names``; None without
    reserves), ``force_max`` each muscle's σ_max·A [N]. Printing one gives
    :meth:`summary`; :meth:`to_dataframe` the columns as a pandas DataFrame."""

    model: str
    coords: str
    cost: str
    p: float
    time: np.ndarray = field(repr=False)
    muscle_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    sigma: np.ndarray = field(repr=False)  # (K, m) Pa, NaN where no solution
    force: np.ndarray = field(repr=False)  # (K, m) N
    reactions: dict[str, np.ndarray] = field(repr=False)  # joint → (K, 2) on the child [N]
    status: np.ndarray = field(repr=False)  # (K,) "optimal" | "infeasible" | "failed"
    residual: np.ndarray = field(repr=False)  # (K,) ‖Bσ − τ‖∞ of the equations of motion
    solution: Solution = field(repr=False)
    synthetic: bool
    notes: str = field(default="", repr=False)
    problem: JointProblem | NaturalProblem | None = field(default=None, repr=False)
    theta: np.ndarray | None = field(default=None, repr=False)  # (K, joints) rad
    #: names of the equation rows (the reserves'), after their coordinates
    coordinate_names: tuple[str, ...] = field(default=(), repr=False)
    reserve: np.ndarray | None = field(default=None, repr=False)  # (K, rows)
    force_max: np.ndarray | None = field(default=None, repr=False)  # (m,) N
    model_hash: str = field(default="", repr=False)
    source: str = field(default="", repr=False)

    def __repr__(self) -> str:
        return f"<MotionSolution\n{self.summary()}>"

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
            if self.reserve is not None:
                ok = self.status == "optimal"
                worst = np.max(np.abs(self.reserve[ok]), axis=0)
                units = self._reserve_units()
                lines.append(
                    "  peak |reserve|: "
                    + ", ".join(
                        f"{n} {w:.3g} {u}"
                        for n, w, u in zip(self.coordinate_names, worst, units, strict=True)
                    )
                )
        bad = np.flatnonzero(self.status != "optimal")
        if len(bad):
            lines.append(
                f"  frames without a solution: {', '.join(map(str, bad[:20]))}"
                + (" …" if len(bad) > 20 else "")
                + f" (max residual {np.nanmax(self.residual[bad]):.3g})"
            )
        return "\n".join(lines)

    def _reserve_units(self) -> list[str]:
        """The unit of each equation row's reserve: N·m for the equation of an angle
        (``phi_``, ``theta_``, ``th_`` coordinates), N for a point or centre coordinate."""
        return [
            "N m" if n.startswith(("phi_", "theta_", "th_")) else "N"
            for n in self.coordinate_names
        ]

    def column_units(self) -> dict[str, tuple[str, str]]:
        """Every column of :meth:`columns` (and ``time``, ``status``): (unit, meaning)."""
        units: dict[str, tuple[str, str]] = {
            "time": ("s", "time"),
            "status": ("", "optimal, infeasible or failed"),
        }
        if self.theta is not None:
            for j in self.joint_names:
                units[f"theta_{j}"] = ("rad", f"angle of joint {j}: phi_child - phi_parent")
        for m in self.muscle_names:
            units[f"sigma_{m}"] = ("Pa", f"stress of muscle {m}")
        for m in self.muscle_names:
            units[f"F_{m}"] = ("N", f"force of muscle {m}")
        for j in self.reactions:
            for ax in ("x", "y"):
                units[f"R_{j}_{ax}"] = (
                    "N", f"reaction at joint {j}: force on the child from the parent, global {ax}"
                )
        if self.reserve is not None:
            for n, u in zip(self.coordinate_names, self._reserve_units(), strict=True):
                units[f"reserve_{n}"] = (u, f"reserve actuator of the equation of {n}")
        units["residual"] = ("", "max |B sigma - tau| of the equations of motion (their units)")
        return units

    def columns(self) -> dict[str, np.ndarray]:
        """The numeric columns, in the order of the outputs (SI units)."""
        cols: dict[str, np.ndarray] = {}
        if self.theta is not None:
            for i, j in enumerate(self.joint_names):
                cols[f"theta_{j}"] = self.theta[:, i]
        for i, m in enumerate(self.muscle_names):
            cols[f"sigma_{m}"] = self.sigma[:, i]
        for i, m in enumerate(self.muscle_names):
            cols[f"F_{m}"] = self.force[:, i]
        for j, r in self.reactions.items():
            cols[f"R_{j}_x"] = r[:, 0]
            cols[f"R_{j}_y"] = r[:, 1]
        if self.reserve is not None:
            for i, n in enumerate(self.coordinate_names):
                cols[f"reserve_{n}"] = self.reserve[:, i]
        cols["residual"] = self.residual
        return cols

    def to_dataframe(self):
        """The columns (``time``, ``status``, angles, σ, F, reactions, reserves, residual)
        as a :class:`pandas.DataFrame` (pandas must be installed), metadata in ``attrs``."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe() needs pandas (pip install pandas)") from None
        frame = pd.DataFrame({"time": self.time, "status": self.status, **self.columns()})
        frame.attrs.update(self.metadata())
        return frame

    def metadata(self) -> dict:
        """What the run was: model (name, content hash, file), cost, p, coordinates, solver,
        the motion (synthetic or not, source, smoothing notes), frame counts by status and
        each column's unit and meaning — the JSON sidecar of the outputs."""
        from symbio import __version__

        counts = {k: int(np.sum(self.status == k)) for k in ("optimal", "infeasible", "failed")}
        return {
            "written_by": f"symbio {__version__} solve",
            "model": self.model,
            "model_hash": self.model_hash,
            "model_file": self.source,
            "cost": self.cost,
            "p": self.p,
            "coordinates": self.coords,
            "solver": str(self.solution.solver),
            "synthetic": self.synthetic,
            "motion": {
                "frames": int(len(self.time)),
                "synthetic": self.synthetic,
                "notes": [ln for ln in (one_line(x) for x in self.notes.splitlines()) if ln],
            },
            "muscles": (
                {m: {"F_max": float(f)} for m, f in zip(self.muscle_names, self.force_max,
                                                          strict=True)}
                if self.force_max is not None else {}
            ),
            "status": counts,
            "frames_without_solution": [int(k) for k in np.flatnonzero(self.status != "optimal")],
            "columns": {n: {"unit": u, "meaning": m} for n, (u, m) in self.column_units().items()},
        }

    def header(self) -> list[str]:
        """The description of the run, one line each (notes of the .sto header)."""
        lines = [
            f"symbio solve: model {self.model}, cost {self.cost}, p {self.p:g}, "
            f"coordinates {self.coords}, solver {self.solution.solver}",
            *(
                [
                    "SYNTHETIC motion: stands in for the recorded motion of seed 004, which is "
                    "not available"
                ]
                if self.synthetic and "SYNTHETIC" not in self.notes
                else []
            ),
            *(self.notes.splitlines() if self.notes else []),
        ]
        return [text for text in map(one_line, lines) if text]

    def to_csv(self, path: str | Path) -> Path:
        """Write ``time``, ``status`` and :meth:`columns` (SI units) as a plain CSV that
        ``pandas.read_csv`` and spreadsheets open as it is — one header row, LF line ends,
        empty cells where a frame has no solution — and the run's :meth:`metadata` (units
        included) to the JSON sidecar ``<path>.json``. Returns the sidecar's path."""
        cols = self.columns()
        with replacing_file(path, "w", newline="") as fh:  # whole or not at all
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["time", "status", *cols])
            K = len(self.time)
            # the numbers as Python floats, row by row (repr: the shortest exact form;
            # an empty cell where a frame has no solution)
            table = (np.column_stack([np.asarray(c, float) for c in cols.values()]).tolist()
                     if cols else [[] for _ in range(K)])
            times = np.asarray(self.time, float).tolist()
            finite = math.isfinite
            for t, status, row in zip(times, self.status, table, strict=True):
                w.writerow([repr(t), status, *[repr(v) if finite(v) else "" for v in row]])
        return self._sidecar(path, data_format="csv")

    def _sidecar(self, path: str | Path, **extra) -> Path:
        meta = {"data_file": Path(path).name, **extra, **self.metadata()}
        sidecar = Path(str(path) + ".json")
        write_text(sidecar, json.dumps(meta, indent=2, ensure_ascii=False) + "\n")
        return sidecar

    def activation(self) -> np.ndarray:
        """F / F_max per muscle (K, m): the activation of an ideal force generator, as
        OpenSim's StaticOptimization reports it without muscle physiology."""
        if self.force_max is None:
            raise ValueError("this solution carries no muscle F_max (solve it with solve_motion)")
        return self.force / self.force_max

    def to_sto(self, path: str | Path) -> tuple[Path, Path]:
        """Write OpenSim's StaticOptimization layout: the forces of every actuator (the
        muscles, then the reserves as ``reserve_<coordinate>``) to ``path`` and the muscles'
        activations (F/F_max) to ``<stem>_activation.sto`` beside it, and the run's metadata
        to ``<path>.json``. Returns (activation file, sidecar)."""
        from symbio.motion import write_sto

        path = Path(path)
        forces = {m: self.force[:, i] for i, m in enumerate(self.muscle_names)}
        if self.reserve is not None:
            for i, n in enumerate(self.coordinate_names):
                forces[f"reserve_{n}"] = self.reserve[:, i]
        common = dict(in_degrees=False, notes="; ".join(self.header()),
                      synthetic=self.synthetic, source="symbio solve")
        write_sto(path, self.time, forces, name="Static Optimization", linear=tuple(forces),
                  **common)
        act_path = path.with_name(f"{path.stem}_activation{path.suffix}")
        act = {m: self.activation()[:, i] for i, m in enumerate(self.muscle_names)}
        write_sto(act_path, self.time, act, name="Static Optimization", linear=tuple(act),
                  **common)
        return act_path, self._sidecar(path, data_format="sto",
                                       activation_file=act_path.name)

    def save(self, path: str | Path) -> list[Path]:
        """CSV or OpenSim .sto by extension (:data:`RESULT_SUFFIXES`), with the JSON
        sidecar; any other extension is a :class:`SolveError`. Returns the files written."""
        suffix = Path(path).suffix.lower()
        if suffix == ".sto":
            return [Path(path), *self.to_sto(path)]
        if suffix == ".csv":
            return [Path(path), self.to_csv(path)]
        raise SolveError(
            f"{path}: results are written as .csv (with a .json sidecar) or OpenSim .sto, "
            f"not {suffix or 'a file without an extension'}"
        )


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
        joint_names=tuple(traj.joint_names),  # the order of traj.theta (segment order)
        sigma=sol.sigma,
        force=sol.force,
        reactions=reactions,
        status=sol.status,
        residual=sol.residual,
        solution=sol,
        synthetic=bool(traj.synthetic),
        notes=getattr(traj, "notes", "") or "",
        problem=problem,
        theta=traj.theta,
        coordinate_names=tuple(fm.equation_row_names()),
        reserve=sol.reserve,
        force_max=np.array([m.force_max for m in model.muscles]),
        model_hash=content_hash(model),
        source=str(model.source or ""),
    )
