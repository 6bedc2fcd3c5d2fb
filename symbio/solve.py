"""Muscle forces from motion: the pipeline behind ``symbio solve``.

model → kernels (generated, C or NumPy) → motion (markers/angles → q, q̇, q̈ and x, ẋ, ẍ)
→ per-frame problem (20) or (21) → static optimization → σ, F and joint reactions.

>>> from symbio.model import load_model
>>> res = solve_motion(load_model("upper_limb"), "synthetic", cost="stress", p=2)
>>> res.force.shape[1], res.synthetic
(8, True)
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO

import numpy as np

from symbio import progress as _progress
from symbio import tabular
from symbio.atomic import replacing_file, write_text
from symbio.formulations import formulation
from symbio.kernels import casadi_functions, kernel_package
from symbio.model import Model, content_hash
from symbio.model.text import one_line
from symbio.motion import Trajectory, load_motion
from symbio.motion.formats.sto import sto_header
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
from symbio.optimize.physiology import MUSCLE_MODELS, ActivationMap, Activations, MuscleModel
from symbio.optimize.solution import concatenated, merged_solver
from symbio.tabular import write_rows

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


def takes_p(cost: str) -> bool:
    """Whether the cost named ``cost`` (as :func:`cost_label` names it) has a power p: not
    min–max, not the pseudoinverse (their outputs state no p)."""
    return cost != "minmax" and not cost.startswith("pseudoinverse")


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
    reserves), ``force_max`` each muscle's σ_max·A [N] (F₀ of a Hill unit in a
    physiological solve). Printing one gives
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
    #: "ideal" (F = A σ), or the physiological model the forces came from ("phys2", …)
    muscle_model: str = field(default="ideal", repr=False)
    #: (K, m) the activations a of a physiological solve (None: ideal, F/F_max)
    activations: np.ndarray | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        return f"<MotionSolution\n{self.summary()}>"

    def summary(self, tally: RunTally | None = None) -> str:
        """What the run gave, a few lines: frames by status, peak forces, reactions and
        reserves, the frames without a solution. ``tally``: the frames to speak of when
        they were solved in chunks (:class:`RunTally`; by default this solution's)."""
        t = tally or RunTally.of(self)
        n_ok = t.counts["optimal"]
        lines = [
            f"{self.model}: {t.frames} frames, cost {self.cost}"
            + (f" (p = {self.p:g})" if takes_p(self.cost) else "") + ", "
            f"{self.coords} coordinates, solver {t.solver}"
            + ("" if self.muscle_model == "ideal" else f", muscles {self.muscle_model}"),
            f"  optimal {n_ok}, infeasible {t.counts['infeasible']}, "
            f"failed {t.counts['failed']}",
        ]
        if self.synthetic:
            lines.append("  motion: SYNTHETIC (stands in for the paper's unavailable recording)")
        if n_ok:
            lines.append(
                "  peak forces [N]: "
                + ", ".join(
                    f"{m} {f:.1f}" for m, f in zip(self.muscle_names, t.peak_force, strict=True)
                )
            )
            for j, r in t.peak_reaction.items():
                lines.append(f"  peak reaction at {j}: {r:.1f} N")
            if t.peak_reserve is not None:
                units = self._reserve_units()
                lines.append(
                    "  peak |reserve|: "
                    + ", ".join(
                        f"{n} {w:.3g} {u}"
                        for n, w, u in zip(self.coordinate_names, t.peak_reserve, units,
                                           strict=True)
                    )
                )
        bad = t.without_solution
        if bad:
            lines.append(
                f"  frames without a solution: {', '.join(map(str, bad[:20]))}"
                + (" …" if len(bad) > 20 else "")
                + f" (max residual {t.worst_residual:.3g})"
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
            units[f"sigma_{m}"] = ("Pa", f"stress of muscle {m}" + (
                " (F/A)" if self.activations is not None else ""))
        for m in self.muscle_names:
            units[f"F_{m}"] = ("N", f"force of muscle {m}")
        if self.activations is not None:
            for m in self.muscle_names:
                units[f"a_{m}"] = ("", f"activation of muscle {m} ({self.muscle_model})")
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
        if self.activations is not None:
            for i, m in enumerate(self.muscle_names):
                cols[f"a_{m}"] = self.activations[:, i]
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

    def metadata(self, tally: RunTally | None = None) -> dict:
        """What the run was: model (name, content hash, file), cost, p, coordinates, solver,
        the motion (synthetic or not, source, smoothing notes), frame counts by status and
        each column's unit and meaning — the JSON sidecar of the outputs. ``tally`` as in
        :meth:`summary`."""
        from symbio import __version__

        t = tally or RunTally.of(self)
        return {
            "written_by": f"symbio {__version__} solve",
            "model": self.model,
            "model_hash": self.model_hash,
            "model_file": self.source,
            "cost": self.cost,
            "p": self.p if takes_p(self.cost) else None,
            "muscle_model": self.muscle_model,
            "coordinates": self.coords,
            "solver": t.solver,
            "synthetic": self.synthetic,
            "motion": {
                "frames": t.frames,
                "synthetic": self.synthetic,
                "notes": [ln for ln in (one_line(x) for x in self.notes.splitlines()) if ln],
            },
            "muscles": (
                {m: {"F_max": float(f)} for m, f in zip(self.muscle_names, self.force_max,
                                                          strict=True)}
                if self.force_max is not None else {}
            ),
            "status": dict(t.counts),
            "frames_without_solution": list(t.without_solution),
            "columns": {n: {"unit": u, "meaning": m} for n, (u, m) in self.column_units().items()},
        }

    def header(self, solver: str | None = None) -> list[str]:
        """The description of the run, one line each (notes of the .sto header);
        ``solver``: the label of the whole run when this is one of its chunks."""
        lines = [
            f"symbio solve: model {self.model}, cost {self.cost}, "
            + (f"p {self.p:g}, " if takes_p(self.cost) else "")
            + f"coordinates {self.coords}, solver {solver or self.solution.solver}"
            + ("" if self.muscle_model == "ideal" else f", muscles {self.muscle_model}"),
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
        return self._write(path, ".csv")[-1]

    def activation(self) -> np.ndarray:
        """The activations per muscle (K, m): those solved for with muscle physiology, else
        F / F_max (an ideal force generator's, as OpenSim's StaticOptimization reports it
        without muscle physiology)."""
        if self.activations is not None:
            return self.activations
        if self.force_max is None:
            raise ValueError("this solution carries no muscle F_max (solve it with solve_motion)")
        return self.force / self.force_max

    def to_sto(self, path: str | Path) -> tuple[Path, Path]:
        """Write OpenSim's StaticOptimization layout: the forces of every actuator (the
        muscles, then the reserves as ``reserve_<coordinate>``) to ``path`` and the muscles'
        activations (F/F_max) to ``<stem>_activation.sto`` beside it, and the run's metadata
        to ``<path>.json``. Returns (activation file, sidecar)."""
        written = self._write(path, ".sto")
        return written[1], written[2]

    def save(self, path: str | Path) -> list[Path]:
        """CSV or OpenSim .sto by extension (:data:`RESULT_SUFFIXES`), with the JSON
        sidecar; any other extension is a :class:`SolveError`. Returns the files written."""
        return self._write(path, None)

    def _write(self, path: str | Path, suffix: str | None) -> list[Path]:
        with ResultWriter(path, suffix=suffix) as out:
            out.add(self)
        return out.written

    @classmethod
    def concatenate(cls, parts: Iterable[MotionSolution]) -> MotionSolution:
        """One solution of the frames of several (a motion's consecutive chunks, as
        :func:`solve_chunks` yields them), one after the other. The joined solution holds
        no ``problem`` unless there is one part."""
        parts = list(parts)
        if len(parts) == 1:
            return parts[0]
        first = parts[0]

        def cat(name: str):
            return concatenated(parts, name)

        return cls(
            model=first.model, coords=first.coords, cost=first.cost, p=first.p,
            time=cat("time"), muscle_names=first.muscle_names,
            joint_names=first.joint_names, sigma=cat("sigma"), force=cat("force"),
            reactions={j: np.concatenate([x.reactions[j] for x in parts])
                       for j in first.reactions},
            status=cat("status"), residual=cat("residual"),
            solution=Solution.concatenate([x.solution for x in parts]),
            synthetic=first.synthetic, notes=first.notes, problem=None, theta=cat("theta"),
            coordinate_names=first.coordinate_names, reserve=cat("reserve"),
            force_max=first.force_max, model_hash=first.model_hash, source=first.source,
            muscle_model=first.muscle_model, activations=cat("activations"),
        )


@dataclass
class RunTally:
    """What a run's summary and metadata say of its frames, gathered chunk by chunk
    (:meth:`add`), so that a long run need not keep its frames: frame counts by status,
    the frames without a solution (and their worst residual), peak forces, reaction
    magnitudes and |reserve| over the optimal frames, and the solver label."""

    frames: int = 0
    counts: dict[str, int] = field(
        default_factory=lambda: {"optimal": 0, "infeasible": 0, "failed": 0}
    )
    without_solution: list[int] = field(default_factory=list)
    worst_residual: float = math.nan
    peak_force: np.ndarray | None = None
    peak_reaction: dict[str, float] = field(default_factory=dict)
    peak_reserve: np.ndarray | None = None
    _solutions: list[Solution] = field(default_factory=list, repr=False)

    @classmethod
    def of(cls, solution: MotionSolution) -> RunTally:
        """The tally of one solution's frames."""
        tally = cls()
        tally.add(solution)
        return tally

    @property
    def solver(self) -> str:
        """The solver label of the frames so far (fallbacks summed over the chunks)."""
        return merged_solver(self._solutions)[0] if self._solutions else ""

    def add(self, part: MotionSolution) -> None:
        """Count the frames of ``part``, the run's next chunk."""
        status = np.asarray(part.status)
        ok = status == "optimal"
        bad = np.flatnonzero(~ok)
        self.counts["optimal"] += len(status) - bad.size
        others = status[bad]  # the other statuses are read only where there are any
        for k in self.counts:
            if k != "optimal":
                self.counts[k] += int(np.sum(others == k))
        if bad.size:
            self.without_solution.extend(int(k) + self.frames for k in bad)
            with np.errstate(invalid="ignore"):
                worst = part.residual[bad]
                if np.any(np.isfinite(worst)):
                    self.worst_residual = float(np.fmax(self.worst_residual,
                                                        np.nanmax(worst)))
        if ok.any():
            rows = ok if bad.size else slice(None)  # a copy only when some frames are out
            peak = _column_max(part.force[rows])
            self.peak_force = peak if self.peak_force is None else np.maximum(
                self.peak_force, peak)
            for j, r in part.reactions.items():
                x, y = r[rows, 0], r[rows, 1]
                mag = math.sqrt(float(np.max(x * x + y * y)))  # the largest |R|
                self.peak_reaction[j] = max(self.peak_reaction.get(j, -math.inf), mag)
            if part.reserve is not None:
                worst_r = _column_max(np.abs(part.reserve[rows]))
                self.peak_reserve = worst_r if self.peak_reserve is None else np.maximum(
                    self.peak_reserve, worst_r)
        info = getattr(part.solution, "info", None) or {}
        self._solutions.append(_LabelOnly(str(part.solution.solver),
                                          info.get("fallback_frames", {})))
        self.frames += len(status)


def _column_max(x: np.ndarray) -> np.ndarray:
    """Each column's largest value of a (K, m) array, column by column: NumPy's reduction
    along the rows of a narrow array walks it row by row, four times slower."""
    return np.array([c.max() for c in x.T])


@dataclass(frozen=True)
class _LabelOnly:
    """What :func:`merged_solver` reads of a chunk's solution (its label and fallbacks)."""

    solver: str
    fallback_frames: dict

    @property
    def info(self) -> dict:
        return {"fallback_frames": self.fallback_frames}


class ResultWriter:
    """A run's results written as its chunks come (:func:`solve_chunks`), whole or not at
    all: ``path`` (.csv: ``time``, ``status`` and :meth:`MotionSolution.columns`; .sto:
    OpenSim's StaticOptimization forces, with ``<stem>_activation.sto`` beside it) and the
    JSON sidecar ``<path>.json`` with the run's metadata, each written to a temporary
    sibling and renamed into place when the block ends without an exception (an
    interrupted run leaves the old files). After the block, :attr:`written` lists the
    files and :attr:`tally` the frames (:meth:`MotionSolution.summary` takes it).

    >>> import tempfile, pathlib
    >>> from symbio.model import load_model
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "r.csv"
    >>> parts = solve_chunks(load_model("upper_limb"), "synthetic", chunk_frames=200)
    >>> with ResultWriter(out) as w:
    ...     for part in parts:
    ...         w.add(part)
    >>> [f.name for f in w.written], w.tally.frames
    (['r.csv', 'r.csv.json'], 360)
    """

    def __init__(self, path: str | Path, *, suffix: str | None = None,
                 engine: str = "auto") -> None:
        self.path = Path(path)
        self.suffix = (suffix or self.path.suffix).lower()
        if self.suffix not in RESULT_SUFFIXES:
            raise SolveError(
                f"{path}: results are written as .csv (with a .json sidecar) or OpenSim "
                f".sto, not {self.path.suffix or 'a file without an extension'}"
            )
        self.engine = engine
        self.tally = RunTally()
        self.written: list[Path] = []
        self._first: MotionSolution | None = None
        self._stack: contextlib.ExitStack | None = None
        self._files: dict[str, IO[bytes]] = {}
        self._pool: ThreadPoolExecutor | None = None
        self._pending: Future | None = None
        #: each chunk's rows go to the disk while the next is formatted and solved, so
        #: that closing the file (its fsync) has only the last one left to write
        self._syncer: ThreadPoolExecutor | None = None
        self._syncs: list[Future] = []

    @property
    def activation_path(self) -> Path:
        """The activations' file of a .sto output."""
        return self.path.with_name(f"{self.path.stem}_activation{self.path.suffix}")

    def __enter__(self) -> ResultWriter:
        self._stack = contextlib.ExitStack()
        self._stack.__enter__()
        try:
            self._files["main"] = self._stack.enter_context(replacing_file(self.path, "wb"))
            if self.suffix == ".sto":
                # rows first (the header names the solver, known at the end), then joined
                self._files["act"] = self._stack.enter_context(
                    replacing_file(self.activation_path, "wb"))
                for k in ("main_rows", "act_rows"):
                    self._files[k] = self._stack.enter_context(
                        tempfile.TemporaryFile(dir=self.path.parent or "."))
        except BaseException:
            self._stack.__exit__(*sys.exc_info())
            raise
        return self

    def add(self, part: MotionSolution) -> None:
        """Write the rows of ``part``, the run's next chunk of frames: in a background
        thread (Polars formats without Python's lock, so the next chunk is solved
        meanwhile), one chunk at a time — the previous chunk's rows are written, and its
        errors raised, before this one is taken."""
        self._wait()
        if self._first is None:
            self._first = replace(part, problem=None)  # the names and labels, not the data
            if self.engine == "auto":  # one formatter for the whole file, by its first chunk
                long = len(part.time) >= tabular.POLARS_FROM_ROWS
                self.engine = "polars" if long and tabular.polars_available() else "python"
            if self.suffix == ".csv":
                cols = ["time", "status", *part.columns()]
                self._files["main"].write((",".join(cols) + "\n").encode())
        if self._pool is None:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="symbio-writer")
        self._pending = self._pool.submit(self._write_rows, part)
        self.tally.add(part)  # while the rows are formatted

    def _wait(self) -> None:
        """Wait for the rows being written (raising what their writing raised)."""
        pending, self._pending = self._pending, None
        if pending is not None:
            pending.result()

    def _write_rows(self, part: MotionSolution) -> None:
        if self.suffix == ".csv":
            main = self._files["main"]
            write_rows(main, [part.time, part.status, *part.columns().values()],
                       ",", engine=self.engine)
            main.flush()
            if self._syncer is None:
                self._syncer = ThreadPoolExecutor(1, thread_name_prefix="symbio-sync")
            self._syncs.append(self._syncer.submit(_data_sync, main.fileno()))
        else:
            forces, act = _sto_columns(part)
            for rows, cols, path in (("main_rows", forces, self.path),
                                     ("act_rows", act, self.activation_path)):
                with _naming(path):  # the rows' scratch file: name the output
                    write_rows(self._files[rows], [part.time, *cols.values()], "\t",
                               missing="nan", engine=self.engine)

    def __exit__(self, kind, value, tb) -> bool:
        stack, self._stack = self._stack, None
        try:
            if kind is None:
                self._wait()
                for sync in self._syncs:  # the chunks on disk (raising what that raised)
                    with _naming(self.path):
                        sync.result()
        except BaseException:
            self._close_pool()
            stack.__exit__(*sys.exc_info())
            raise
        self._close_pool()  # the writing thread done before the files are closed
        if kind is None:
            try:
                self._finish()
            except BaseException:
                stack.__exit__(*sys.exc_info())
                raise
        stack.__exit__(kind, value, tb)
        if kind is None:
            self.written = [self.path, *( [self.activation_path] if self.suffix == ".sto"
                                          else []), self._sidecar]
        return False

    def _close_pool(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        self._pending = None
        if self._syncer is not None:  # no sync may outlive the file it syncs
            self._syncer.shutdown(wait=True)
            self._syncer = None
        self._syncs = []

    def _finish(self) -> None:
        first = self._first
        if first is None:
            raise SolveError(f"{self.path}: no frames were written")
        if self.suffix == ".sto":
            forces, act = _sto_columns(first)
            common = dict(in_degrees=False, notes="; ".join(first.header(self.tally.solver)),
                          synthetic=first.synthetic, source="symbio solve")
            for out, rows, cols, path in (("main", "main_rows", forces, self.path),
                                          ("act", "act_rows", act, self.activation_path)):
                with _naming(path):  # name this output (the other is open too)
                    self._files[out].write(sto_header(
                        "Static Optimization", self.tally.frames, cols, **common).encode())
                    self._files[rows].seek(0)
                    shutil.copyfileobj(self._files[rows], self._files[out], 1 << 20)
            extra = {"data_format": "sto", "activation_file": self.activation_path.name}
        else:
            extra = {"data_format": "csv"}
        meta = {"data_file": self.path.name, **extra, **first.metadata(self.tally)}
        self._sidecar = Path(str(self.path) + ".json")
        write_text(self._sidecar, json.dumps(meta, indent=2, ensure_ascii=False) + "\n")


def _data_sync(fd: int) -> None:
    """The file's data to the disk (fdatasync where there is one); a device or a pipe
    (``-o /dev/stdout``) has nothing to sync."""
    if stat.S_ISREG(os.fstat(fd).st_mode):
        getattr(os, "fdatasync", os.fsync)(fd)


@contextlib.contextmanager
def _naming(path: Path) -> Iterator[None]:
    """An OSError without a file name (a scratch file's, a write to an open output) restated
    about ``path``, so that the message names the output the user asked for."""
    try:
        yield
    except OSError as exc:
        if exc.errno is None or exc.filename is not None:
            raise
        raise OSError(exc.errno, exc.strerror, str(path)) from exc


def _sto_columns(part: MotionSolution) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The force columns (muscles, then ``reserve_<coordinate>``) and the activation
    columns (F/F_max) of OpenSim's StaticOptimization outputs."""
    forces = {m: part.force[:, i] for i, m in enumerate(part.muscle_names)}
    if part.reserve is not None:
        for i, n in enumerate(part.coordinate_names):
            forces[f"reserve_{n}"] = part.reserve[:, i]
    act = part.activation()
    return forces, {m: act[:, i] for i, m in enumerate(part.muscle_names)}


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


#: frames solved at once by :func:`solve_chunks` (and so :func:`solve_motion`): bounds
#: the working memory of a long motion (about 3.5 kB per frame while a chunk is solved)
CHUNK_FRAMES = 50_000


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
    chunk_frames: int | None = None,
    muscles: str | MuscleModel = "ideal",
    solver: str = "auto",
    **motion_options,
) -> MotionSolution:
    """Solve the muscle forces of ``motion`` (a file, ``"synthetic"``, or a
    :class:`~symbio.motion.Trajectory`) in coordinate set ``coords`` with the given cost
    (eqs. 22–24, relative, min–max, or the pseudoinverse of eq. 25). ``kernels_dir`` names
    a kernel package to use (as ``symbio compile`` wrote it); by default one is found or
    compiled (:mod:`symbio.kernels`). ``solver`` is :class:`StaticOptimization`'s
    (``"auto"``: the active-set method for p = 2, Newton steps of exact QPs for other p,
    HiGHS for the LPs; ``"ipopt"`` the NLP built from the emitted CasADi functions).

    A motion longer than ``chunk_frames`` (default :data:`CHUNK_FRAMES`) is solved in chunks
    of that many frames (:func:`solve_chunks`; the frames are independent: the numbers are
    those of one solve, bit for bit in minimal coordinates for the p = 2 costs and the
    pseudoinverse, to the solvers' tolerance where IPOPT warm-starts a frame from the one
    before or qpOASES takes frames the active set leaves) and the chunks joined; the
    result then holds no ``problem``. To keep only one chunk in
    memory at a time, iterate :func:`solve_chunks` (``symbio solve`` does, writing each
    chunk's rows as it comes: :class:`ResultWriter`)."""
    parts = list(solve_chunks(
        model, motion, cost=cost, p=p, coords=coords, form=form, reserve=reserve,
        progress=progress, backend=backend, kernels_dir=kernels_dir,
        chunk_frames=chunk_frames, muscles=muscles, solver=solver, **motion_options,
    ))
    return MotionSolution.concatenate(parts)


def solve_chunks(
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
    chunk_frames: int | None = None,
    muscles: str | MuscleModel = "ideal",
    solver: str = "auto",
    **motion_options,
) -> Iterator[MotionSolution]:
    """:func:`solve_motion` chunk by chunk: the motion is read and smoothed whole (a few
    numbers per frame), then its frames are solved ``chunk_frames`` at a time, each chunk
    yielded as a :class:`MotionSolution` of its own frames (times and all) as soon as it
    is solved. The power cost with a regularization or with reserves takes scales from
    the whole motion and is solved in one piece. The kernels are loaded once; bad requests
    (:class:`SolveError`) and bad motions are raised before the first chunk.

    >>> from symbio.model import load_model
    >>> parts = list(solve_chunks(load_model("upper_limb"), "synthetic", chunk_frames=100))
    >>> [len(part.time) for part in parts]
    [100, 100, 100, 60]
    """
    chunk_frames = CHUNK_FRAMES if chunk_frames is None else chunk_frames
    if int(chunk_frames) != chunk_frames or chunk_frames < 1:
        raise SolveError(f"chunk_frames must be a whole number >= 1, got {chunk_frames!r}")
    chunk_frames = int(chunk_frames)
    fm = formulation(coords, model)
    method = cost_method(cost, p)
    if isinstance(method, Cost):
        try:  # the solver and the cost together (before any work)
            StaticOptimization(method, form=form, solver=solver)
        except ValueError as e:
            raise SolveError(str(e)) from None
    elif solver != "auto":
        raise SolveError(f"the pseudoinverse (eq. 25) takes no solver, got {solver!r}")
    physiology = muscle_model(muscles)
    if physiology is not None and isinstance(method, PseudoInverse):
        raise SolveError(f"the pseudoinverse (eq. 25) solves for stresses; --muscle-model "
                         f"{physiology.name} needs an optimization cost")
    if physiology is not None:
        from symbio.geometry.fibres import check_fibres

        why = physiology.refuses(method, reserve)
        if why is not None:
            raise SolveError(f"--muscle-model {physiology.name} cannot take {why}; phys2 "
                             "can")
        check_fibres(model)  # a fibre over the whole range, or a ModelError with the posture
    traj = (
        motion.for_model(model)
        if isinstance(motion, Trajectory)
        else load_motion(model, motion, **motion_options)
    )
    package = kernel_package(model, (fm.name,), kernels_dir=kernels_dir)
    kernels = package.load(backend)
    # the emitted CasADi functions are the NLPs' source: needed for costs that are neither
    # linear nor quadratic only (LPs and QPs are solved from the numbers)
    # (a physiological problem is in activations: its NLPs are built from the numbers)
    needs_nlp = isinstance(method, Cost) and not (method.is_linear or method.is_quadratic)
    functions = casadi_functions(package) if needs_nlp and physiology is None else None
    K = len(traj)
    if _scaled_by_the_whole_motion(method, reserve) or (
            physiology is not None and physiology.sequential):
        chunk_frames = K
    if K <= chunk_frames:
        yield _solve_frames(model, fm, method, traj, kernels, functions, form=form,
                            reserve=reserve, progress=progress, muscles=physiology,
                            solver=solver)
        return
    bar = (_progress.bar(K, "static optimization", unit="frame")
           if _progress.shown(progress) else None)
    try:
        for start in range(0, K, chunk_frames):
            part = traj.frames(start, min(K, start + chunk_frames))
            yield _solve_frames(model, fm, method, part, kernels, functions, form=form,
                                reserve=reserve, progress=False, muscles=physiology,
                                solver=solver)
            if bar is not None:
                bar.update(len(part))
    finally:
        if bar is not None:
            bar.close()


def _scaled_by_the_whole_motion(method, reserve: float | None) -> bool:
    """True for the costs whose problem takes a scale from every frame of the motion, so
    that solving it in chunks would change the answer: the power cost's regularization
    (a fraction of the largest shortening speed) and its weights against reserves (the mean
    weight J̄, which varies with the speeds). They are solved in one piece."""
    return isinstance(method, Cost) and method.kind == "power" and (
        bool(method.regularization) or reserve is not None
    )


def _solve_frames(
    model: Model, fm, method, traj: Trajectory, kernels, functions, *, form: str,
    reserve: float | None, progress: bool, muscles: MuscleModel | None = None,
    solver: str = "auto",
) -> MotionSolution:
    """One chunk of :func:`solve_chunks`: the problem of ``traj``'s frames, solved, with
    the joint reactions."""
    problem = build_problem(model, traj, fm, kernels, functions=functions)
    activations = None
    force_max = np.array([m.force_max for m in model.muscles])
    if muscles is not None:
        amap, limits = activation_map(model, fm, kernels, traj)
        force_max = limits.f0  # F₀ of a Hill unit (A σ_max of an ideal generator)
        sol = muscles.solve(StaticOptimization(method, form=form, reserve=reserve,
                                               progress=progress, solver=solver),
                            problem, amap, limits, traj.t)
        activations = sol.sigma
        force = amap.forces(sol.sigma)
        nearest = sol.sigma_least_violation  # of infeasible frames, also in activations
        if nearest is not None:
            nearest = amap.forces(nearest) / problem.pcsa
        # σ = F/A from here on: the stress problem's equations, reactions and outputs hold
        sol = replace(sol, sigma=force / problem.pcsa, force=force,
                      sigma_least_violation=nearest)
        p = method.p
    elif isinstance(method, PseudoInverse):
        if not isinstance(problem, JointProblem):
            raise SolveError(
                f"the pseudoinverse method (eq. 25) solves B σ = τ; the static-optimization "
                f"equations of {fm.name} coordinates carry multipliers (use a set of "
                "minimal coordinates)"
            )
        sol = method.solve(problem)
        p = 2.0
    else:
        sol = StaticOptimization(
            method, form=form, reserve=reserve, progress=progress, solver=solver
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
        force_max=force_max,
        model_hash=content_hash(model),
        source=str(model.source or ""),
        muscle_model="ideal" if muscles is None else muscles.name,
        activations=activations,
    )


#: the muscle models of a solve: ideal force generators (F = A σ), or a MuscleModel
MUSCLE_MODEL_NAMES = ("ideal", *MUSCLE_MODELS)


def muscle_model(muscles: str | MuscleModel | None) -> MuscleModel | None:
    """The :class:`~symbio.optimize.physiology.MuscleModel` a name gives (None for
    ``"ideal"``); objects are returned as they are.

    >>> muscle_model("ideal") is None, muscle_model("phys2").name
    (True, 'phys2')
    """
    if muscles is None or isinstance(muscles, MuscleModel):
        return muscles
    if muscles == "ideal":
        return None
    if muscles not in MUSCLE_MODELS:
        raise SolveError(f"the muscle model must be one of {', '.join(MUSCLE_MODEL_NAMES)}, "
                         f"got {muscles!r}")
    return MUSCLE_MODELS[muscles]()


def activation_map(
    model: Model, coords, kernels, traj: Trajectory, params=None
) -> tuple[ActivationMap, Activations]:
    """Every frame's F = g a + p of every muscle (seed 001 eqs. 13–14) and the muscles'
    activation limits: the kernels' ``muscle_units`` (each Hill unit's force terms from the
    musculotendon length and lengthening velocity, emitted like every other kernel:
    :meth:`symbio.formulations.Equations.muscle_units`); a muscle without a unit is an
    ideal force generator (g = A σ_max, p = 0, a = σ/σ_max ≥ σ_min/σ_max).

    Raises :class:`SolveError` when no muscle has a Hill unit, and naming the muscle and
    the time where the unit has no fibre: a musculotendon length at or below the tendon
    slack length (the tendon is rigid), or shortening faster than its fibres can."""
    fm = formulation(coords, model)
    if not any(m.physiology is not None for m in model.muscles):
        raise SolveError(f"model '{model.name}' gives no muscle a [muscles.NAME.physiology] "
                         "table: a physiological solve needs Hill-type units (see "
                         "docs/model-format.md)")
    q, qd, _ = fm.coordinates(traj)
    s = traj.support_inputs()
    l_mt = fm.kernel(kernels, "muscle_lengths")(q, s, params=params)[:, :, 0]
    gain, offset, _, _ = (x[:, :, 0] for x in fm.kernel(kernels, "muscle_units")(
        q, qd, s, params=params))
    m = len(model.muscles)
    f0, a_min = np.empty(m), np.empty(m)
    tau_act, tau_deact = np.zeros(m), np.zeros(m)
    for j, muscle in enumerate(model.muscles):
        unit = muscle.physiology
        if unit is None:
            f0[j] = muscle.force_max
            a_min[j] = muscle.stress_min / muscle.stress_max
            continue
        key = (f"{model.source}: " if model.source else "") + f"muscles.{muscle.name}.physiology"
        slack = l_mt[:, j] - unit.tendon_slack_length
        if np.any(slack <= 0):
            k = int(np.argmin(slack))
            raise SolveError(
                f"{key}.tendon_slack_length: muscle {muscle.name}'s musculotendon length "
                f"{l_mt[k, j]:.6g} m at t = {traj.t[k]:.6g} s is not longer than its tendon "
                f"slack length {unit.tendon_slack_length:.6g} m: a rigid tendon leaves its "
                "fibres no length (set the path's l0 or the unit's lengths)")
        if np.any(gain[:, j] < 0):
            k = int(np.argmin(gain[:, j]))
            raise SolveError(
                f"{key}.max_contraction_velocity: muscle {muscle.name} shortens faster than "
                f"its fibres can at t = {traj.t[k]:.6g} s (the force-velocity multiplier is "
                "negative)")
        f0[j] = unit.max_isometric_force
        a_min[j] = unit.min_activation
        tau_act[j], tau_deact[j] = unit.activation_time, unit.deactivation_time
    return ActivationMap(gain, offset), Activations(f0, a_min, tau_act, tau_deact)
