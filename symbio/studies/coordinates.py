"""§6.1, Fig. 10: joint coordinates q (eq. 20) versus natural coordinates x (eq. 21) — or
any two coordinate sets: the same stress cost p = 2 solved in each, compared frame by
frame for every muscle force and every joint reaction (exact differences)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.formulations import canonical
from symbio.model import Model
from symbio.motion import Trajectory
from symbio.solve import MotionSolution
from symbio.studies.base import Measurements, Run, Study, StudyResult
from symbio.studies.criteria import (
    THRESHOLDS,
    And,
    Below,
    Criterion,
    NonZero,
    Premise,
    Restated,
    Zero,
)
from symbio.studies.figures import figure_axes, save_figure
from symbio.studies.measures import f_max, infeasible
from symbio.studies.tables import fmt_num


class CoordinatesStudy(Study):
    """The p = 2 stress problem in two coordinate sets (default: absolute angles, the
    paper's q, and natural coordinates x)."""

    name = "coordinates"
    criteria = (
        Criterion(
            "§6.1",
            "Joint (q) and natural (x) formulations give practically equivalent optimal muscle "
            "forces (Fig. 10)",
            "max |F_q − F_x| = {max_dF_text} ({max_dF_over_F_max_text} × F_max) over {frames} "
            "frames",
            And((Below("max_dF_over_F_max", "equal"), Zero("frames_status_differs"))),
            Premise(NonZero("frames_both_solved"), "no frame has a solution in both sets"),
        ),
        Criterion(
            "§6.1",
            "Joint reactions agree between the two formulations (from eq. 11 in q, from λ̂ in x)",
            "{reaction_text}",
            Below("max_dR_over_F_max", "equal"),
            Premise(NonZero("frames_both_solved"), "no frame has a solution in both sets"),
        ),
    )

    final = (
        Restated(
            "§7",
            0,
            "Optimization solutions do not depend on the choice of coordinate system (for this "
            "simple model)",
        ),
    )

    def __init__(self, sets: tuple[str, str] = ("absolute_angles", "natural")) -> None:
        self.sets = (canonical(sets[0]), canonical(sets[1]))

    @property
    def title(self) -> str:
        a, b = self.sets
        return f"{a} vs {b} coordinates, stress cost p = 2 (seed 004 §6.1, Fig. 10)"

    def runs(self, model: Model) -> list[Run]:
        return [Run("q", coords=self.sets[0]), Run("x", coords=self.sets[1])]

    def measure(self, models, sols, traj: Trajectory) -> Measurements:
        model = models["model"]
        sq, sx = sols["q"], sols["x"]
        names = list(sq.muscle_names)
        fmax = f_max(model)
        diff = np.abs(sq.force - sx.force)
        frames: dict[str, np.ndarray] = {"time": sq.time}
        for i, m in enumerate(names):
            frames[f"F_{m}_q"] = sq.force[:, i]
            frames[f"F_{m}_x"] = sx.force[:, i]
            frames[f"dF_{m}"] = sq.force[:, i] - sx.force[:, i]
        both = (sq.status == "optimal") & (sx.status == "optimal")
        rdiff = {}
        for j in sq.reactions:
            for c, axis in enumerate("xy"):
                frames[f"R_{j}_{axis}_q"] = sq.reactions[j][:, c]
                frames[f"R_{j}_{axis}_x"] = sx.reactions[j][:, c]
            d = np.abs(sq.reactions[j] - sx.reactions[j])[both]
            rdiff[j] = float(np.max(d)) if d.size else np.nan
        max_per = np.max(diff[both], axis=0) if both.any() else np.full(len(names), np.nan)
        summary = {
            "muscle": names,
            "F_max_N": list(fmax),
            "peak_F_q_N": list(np.nanmax(sq.force, axis=0)),
            "max_abs_dF_N": list(max_per),
            "max_abs_dF_over_F_max": list(max_per / fmax),
        }
        worst = float(np.nanmax(max_per)) if both.any() else np.nan
        worst_rel = float(np.nanmax(max_per / fmax)) if both.any() else np.nan
        n_lam = getattr(sx.problem, "n_multipliers", 0)
        metrics: dict[str, tuple[float, str]] = {
            "max |F_q - F_x| (all muscles, all frames)": (worst, "N"),
            "max |F_q - F_x| / F_max": (worst_rel, ""),
            f"variables optimized in q ({self.sets[0]}: sigma)": (float(len(names)), ""),
            f"variables optimized in x ({self.sets[1]}: sigma and lambda)": (
                float(len(names) + n_lam),
                "",
            ),
            "infeasible frames, q": (float(infeasible(sq)), "frames"),
            "infeasible frames, x": (float(infeasible(sx)), "frames"),
        }
        for j, v in rdiff.items():
            metrics[f"max |R_{j},q - R_{j},x|"] = (v, "N")
        max_dR = max(rdiff.values()) if rdiff else 0.0
        values = {
            "max_dF_over_F_max": worst_rel,
            "max_dR_over_F_max": max_dR / float(np.max(fmax)),
            "frames_both_solved": float(both.sum()),
            "frames_status_differs": float(np.sum(sq.status != sx.status)),
            "frames": float(len(sq.time)),
        }
        context = {
            "max_dF_text": fmt_num(worst, "N"),
            "max_dF_over_F_max_text": fmt_num(worst_rel),
            "frames": len(sq.time),
            "reaction_text": ", ".join(
                f"max |ΔR_{j}| = {fmt_num(v, 'N')}" for j, v in rdiff.items()
            ),
        }
        notes = [
            f"q = {self.sets[0]}, x = {self.sets[1]}; 'equal' means within "
            f"{THRESHOLDS['equal'].value:g} {THRESHOLDS['equal'].unit}",
            "units: time s, F N, R N (force on the child from the parent, global x, y)",
        ]
        return Measurements(frames, summary, metrics, values, context, notes)

    def draw(self, m: Measurements, sols: dict[str, MotionSolution], out_dir: Path):
        sq, sx = sols["q"], sols["x"]
        names = list(sq.muscle_names)
        diff = np.abs(sq.force - sx.force)
        fig, axes = figure_axes(2, height=3.2)
        for i, name in enumerate(names):
            (line,) = axes[0].plot(sq.time, sq.force[:, i], lw=1.8, label=f"F{i + 1} ({name})")
            axes[0].plot(
                sx.time, sx.force[:, i], ls="--", lw=1.2, color=line.get_color(), label="_nolegend_"
            )
            axes[1].semilogy(sq.time, np.maximum(diff[:, i], 1e-16), label=name)
        a, b = self.sets
        axes[0].set_ylabel("muscle force F [N]")
        axes[0].set_title(f"solid: {a} (q); dashed: {b} (x)")
        axes[0].legend(ncol=4, fontsize=7)
        axes[1].set_ylabel("|F_q − F_x| [N]")
        axes[1].set_xlabel("time t [s]")
        axes[1].set_title("exact difference (floored at 1e-16 N for the log scale)")
        axes[1].legend(ncol=6, fontsize=7)
        return [
            save_figure(
                fig,
                out_dir / "fig10_coordinates.png",
                f"Fig. 10: muscle forces from {a} and {b} coordinates, stress cost p = 2",
                synthetic=sq.synthetic,
            )
        ]


def coordinates_study(
    model: Model, traj: Trajectory, sets: tuple[str, str] = ("absolute_angles", "natural")
) -> StudyResult:
    """Solve the p = 2 stress problem in two coordinate sets and compare the forces of all
    muscles and the joint reactions frame by frame (exact differences)."""
    return CoordinatesStudy(sets).run(model, traj)
