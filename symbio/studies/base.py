"""A study as data: the model variants it compares (chains of model operations,
:class:`~symbio.model.processor.ModelProcessor`), the runs it solves (a variant, a
coordinate set and a cost each), what it measures, and the criteria that turn those
numbers into verdicts (:mod:`symbio.studies.criteria`).

:meth:`Study.run` does the same for every study: build the variants from the base model,
solve every run on the motion (as ``symbio solve`` does), measure, judge. A new study is
one new module with one :class:`Study` subclass.
"""

from __future__ import annotations

import warnings
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from symbio.model import Model
from symbio.model.processor import ModelProcessor
from symbio.motion import MotionError, Trajectory
from symbio.optimize import Cost
from symbio.solve import MotionSolution, solve_motion
from symbio.studies.criteria import Conclusion, Criterion, Restated
from symbio.studies.measures import SYNTHETIC_NOTE
from symbio.studies.tables import write_table

#: the most frames a study solves (each run keeps its problem: about 3.5 kB per frame)
MAX_STUDY_FRAMES = 200_000

__all__ = ["Measurements", "Run", "Study", "StudyResult"]


@dataclass(frozen=True)
class Run:
    """One solve of a study: a variant (by name), a motion (by name, :meth:`Study.motions`),
    a coordinate set and a cost (a name of :data:`symbio.solve.COSTS` with ``p``, or a
    :class:`~symbio.optimize.Cost`)."""

    name: str
    variant: str = "model"
    coords: str = "absolute_angles"
    cost: str | Cost = "stress"
    p: float = 2.0
    motion: str = "task"


@dataclass
class Measurements:
    """What a study measured: per-frame and per-item tables, the key numbers of the report
    (name → (value, unit)), the values its criteria test and the text they quote."""

    frames: dict[str, np.ndarray]
    summary: dict[str, list[Any]]
    metrics: dict[str, tuple[float, str]]
    values: dict[str, float]
    context: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


@dataclass
class StudyResult:
    """Tables, key numbers, conclusions and figures of one study.

    - ``frames``: per-frame table (column name → (K,) array), written as ``<name>.csv``;
    - ``summary``: per-item table (column → list), written as ``<name>_summary.csv``;
    - ``metrics``: the key numbers (name → (value, unit)) reported in report.md;
    - ``conclusions``: the paper's claims with the supporting/contradicting number;
    - ``draw``: draws the figure(s) into a directory and returns their paths.
    """

    name: str
    title: str
    frames: dict[str, np.ndarray]
    summary: dict[str, list[Any]]
    metrics: dict[str, tuple[float, str]]
    conclusions: list[Conclusion]
    synthetic: bool
    draw: Callable[[Path], list[Path]] = field(repr=False)
    notes: list[str] = field(default_factory=list)
    values: dict[str, float] = field(default_factory=dict)
    final: list[Conclusion] = field(default_factory=list)
    context: dict[str, Any] = field(default_factory=dict)

    def write_csv(self, out_dir: str | Path) -> list[Path]:
        """Write the per-frame table and the summary table as CSV; return the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        header = [f"study {self.name}: {self.title}"]
        if self.synthetic:
            header.append(SYNTHETIC_NOTE)
        header += self.notes
        paths = [out / f"{self.name}.csv"]
        write_table(paths[0], self.frames, header)
        if self.summary:
            paths.append(out / f"{self.name}_summary.csv")
            write_table(paths[1], self.summary, header)
        return paths


class Study(ABC):
    """A comparison of runs; subclasses declare :meth:`variants`, :meth:`runs`,
    :attr:`criteria` and implement :meth:`measure` and :meth:`draw`."""

    name: ClassVar[str]
    criteria: ClassVar[tuple[Criterion, ...]] = ()
    #: the paper's final conclusions (§7) this study bears on: judged on its numbers, or
    #: restating one of its conclusions
    final: ClassVar[tuple[Criterion | Restated, ...]] = ()

    @property
    @abstractmethod
    def title(self) -> str: ...

    def variants(self, model: Model) -> dict[str, ModelProcessor]:
        """The models compared, as operations on the base model (default: itself)."""
        return {"model": ModelProcessor()}

    def motions(self, model: Model, traj: Trajectory) -> dict[str, Trajectory]:
        """The motions solved, by name (default: the task's, ``"task"``)."""
        return {"task": traj}

    @abstractmethod
    def runs(self, model: Model) -> list[Run]:
        """The solves of the study."""

    @abstractmethod
    def measure(
        self, models: dict[str, Model], sols: dict[str, MotionSolution], traj: Trajectory
    ) -> Measurements:
        """The numbers of the study (see :class:`Measurements`)."""

    @abstractmethod
    def draw(self, m: Measurements, sols: dict[str, MotionSolution], out_dir: Path) -> list[Path]:
        """The study's figure(s), saved into ``out_dir``."""

    def run(
        self,
        model: Model,
        traj: Trajectory,
        kernels_dir: str | Path | None = None,
        **solve_options: Any,
    ) -> StudyResult:
        """Build the variants, solve the runs, measure and judge; ``kernels_dir`` is a kernel
        package of ``model`` for its own runs (the variants' kernels come from the cache)."""
        if len(traj) > MAX_STUDY_FRAMES:
            raise MotionError(
                f"{len(traj)} frames: a study solves at most {MAX_STUDY_FRAMES} frames (it "
                "keeps every run's problem in memory, about 3.5 kB per frame and run); "
                "study a shorter part of the motion, or solve it whole with symbio solve",
                file=traj.source,
            )
        models = {name: proc(model) for name, proc in self.variants(model).items()}
        motions = self.motions(model, traj)
        sols = {}
        muscles = solve_options.get("muscles", "ideal")
        physiological = getattr(muscles, "name", muscles) != "ideal"
        for r in self.runs(model):
            if physiological and str(r.cost).startswith("pseudoinverse"):
                continue  # eq. 25 solves for stresses: no physiological form (measure says so)
            own = kernels_dir if r.variant == "model" else None
            sols[r.name] = solve_motion(
                models[r.variant],
                motions[r.motion],
                cost=r.cost,
                p=r.p,
                coords=r.coords,
                kernels_dir=own,
                # in one piece: the measures read each run's problem
                chunk_frames=max(1, len(motions[r.motion])),
                **solve_options,
            )
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # frames without a solution are NaN: their statistics are NaN, and judged so
            warnings.simplefilter("ignore", RuntimeWarning)
            m = self.measure(models, sols, traj)
        name = getattr(muscles, "name", muscles)
        if name != "ideal":
            m.notes.append(
                f"muscles: {name} — Hill-type units with a rigid tendon (seed 001, Phys. "
                f"{name[-1]}) where the model file gives them, ideal force generators "
                "elsewhere; every run solves for activations")
        conclusions = [c.judge(m.values, m.context) for c in self.criteria]
        final = [
            f.conclude(conclusions) if isinstance(f, Restated) else f.judge(m.values, m.context)
            for f in self.final
        ]
        return StudyResult(
            name=self.name,
            title=self.title,
            frames=m.frames,
            summary=m.summary,
            metrics=m.metrics,
            conclusions=conclusions,
            synthetic=bool(traj.synthetic),
            draw=lambda out: self.draw(m, sols, Path(out)),
            notes=m.notes,
            values=m.values,
            final=final,
            context=m.context,
        )
