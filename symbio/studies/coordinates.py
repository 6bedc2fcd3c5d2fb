"""§6.1, Fig. 10: joint coordinates q (eq. 20) versus natural coordinates x (eq. 21) — or
any two coordinate sets: the same stress cost p = 2 solved in each, compared frame by
frame for every muscle force and every joint reaction (exact differences).

Exactly, both sets see one motion (x, ẋ, ẍ computed from q), so they can only differ by
rounding. The paper compared two codes, each smoothing its own coordinates: markers
smoothed in x for the natural formulation, angles from the markers smoothed in q for the
joint formulation. Where the second set's coordinates are points that carry markers, the
study does that too (:mod:`symbio.motion.measured`), and measures what makes the two
differ: the smoothed markers' accelerations against those of the smoothed angles, and the
distances between points of one segment, which smoothing in x no longer keeps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.formulations import canonical, formulation
from symbio.model import Model
from symbio.motion import (
    MarkerData,
    MeasuredTrajectory,
    Smoothing,
    Trajectory,
    smooth_markers,
    trajectory_from_data,
)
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
            "max |F_q − F_x| = {max_dF_text} ({max_dF_over_F_max_text} × F_max) over {frames:.0f} "
            "frames",
            And((Below("max_dF_over_F_max", "equal"), Zero("frames_status_differs"))),
            Premise(NonZero("frames_both_solved"), "no frame has a solution in both sets"),
            key="forces",
        ),
        Criterion(
            "§6.1",
            "Joint reactions agree between the two formulations (from eq. 11 in q, from λ̂ in x)",
            "{reaction_text}",
            Below("max_dR_over_F_max", "equal"),
            Premise(NonZero("frames_both_solved"), "no frame has a solution in both sets"),
            key="reactions",
        ),
        Criterion(
            "§6.1",
            "Two codes, one smoothing the markers in x (natural), the other the angles from "
            "the markers in q (joint), give practically equivalent forces",
            "max |F_q − F_x| = {paper_dF_text} ({paper_dF_over_F_max:.2g} × F_max) over "
            "{paper_frames:.0f} frames; caused by the smoothing: the smoothed markers' "
            "accelerations differ from the smoothed angles' by up to {paper_dacc_text}, "
            "their positions by {paper_dpos_text}, and a segment's length varies by up to "
            "{paper_length_text}",
            Below("paper_dF_over_F_max", "practically_equal"),
            Premise(NonZero("paper_frames"), "{paper_reason}"),
            key="two_codes",
        ),
    )

    final = (
        Restated(
            "§7",
            "forces",
            "Optimization solutions do not depend on the choice of coordinate system (for this "
            "simple model)",
        ),
    )

    def __init__(
        self,
        sets: tuple[str, str] = ("absolute_angles", "natural"),
        markers: MarkerData | None = None,
        smoothing: Smoothing | None = None,
    ) -> None:
        self.sets = (canonical(sets[0]), canonical(sets[1]))
        self.markers, self.smoothing = markers, smoothing
        self._paper_reason = ""

    def motions(self, model: Model, traj: Trajectory) -> dict[str, Trajectory]:
        """The task's motion; and, where the second set's coordinates are points that carry
        markers, the paper's two: angles from the markers smoothed in q (``q_paper``) and
        the markers smoothed in x (``x_paper``). The markers are the motion's own (given,
        or by forward kinematics at its frames, then smoothed at those frames)."""
        out = {"task": traj}
        points = formulation(self.sets[1], model).point_coordinates()
        if formulation(self.sets[0], model).point_coordinates() is not None or points is None:
            self._paper_reason = (
                f"the paper's comparison needs angles in the first set and points in the "
                f"second ({self.sets[0]}, {self.sets[1]})"
            )
            return out
        if self.markers is None:
            markers = MarkerData(
                t=traj.t,
                markers={m.name: traj.points([(m.body, m.at)])[0] for m in model.markers},
                synthetic=traj.synthetic,
                source=traj.source,
            )
            smoothing = self.smoothing or Smoothing(output="samples")
        else:
            markers, smoothing = self.markers, self.smoothing or Smoothing()
        q_paper = trajectory_from_data(model, markers, smoothing)
        if traj.loads is not None:  # the same loads, at the re-smoothed motion's frames
            loads = np.column_stack([np.interp(q_paper.t, traj.t, c) for c in traj.loads.T])
            q_paper = q_paper.with_loads(loads)
        x_paper = MeasuredTrajectory.of(q_paper, smooth_markers(markers, smoothing))
        if not x_paper.marker_points(points):
            self._paper_reason = (
                f"not every point of the {self.sets[1]} coordinates carries a marker"
            )
            return out
        self._paper_reason = ""
        self._paper = (q_paper, x_paper, points)
        return {**out, "q_paper": q_paper, "x_paper": x_paper}

    @property
    def title(self) -> str:
        a, b = self.sets
        return f"{a} vs {b} coordinates, stress cost p = 2 (seed 004 §6.1, Fig. 10)"

    def runs(self, model: Model) -> list[Run]:
        runs = [Run("q", coords=self.sets[0]), Run("x", coords=self.sets[1])]
        if not self._paper_reason:  # motions() found the paper's two pipelines
            runs += [
                Run("q_paper", coords=self.sets[0], motion="q_paper"),
                Run("x_paper", coords=self.sets[1], motion="x_paper"),
            ]
        return runs

    def measure(self, models, sols, traj: Trajectory) -> Measurements:
        model = models["model"]
        sq, sx = sols["q"], sols["x"]
        names = list(sq.muscle_names)
        fmax = f_max(model, sq)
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
        values.update(self._paper_values(sols, fmax, frames, metrics))
        context = {
            "paper_reason": self._paper_reason,
            "paper_dF_text": fmt_num(values["paper_dF"], "N"),
            "paper_dacc_text": fmt_num(values["paper_dacc"], "m/s²"),
            "paper_dpos_text": fmt_num(1e3 * values["paper_dpos"], "mm"),
            "paper_length_text": fmt_num(1e3 * values["paper_length"], "mm"),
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

    def _paper_values(self, sols, fmax, frames, metrics) -> dict[str, float]:
        """The paper's two-code comparison: force difference, and its causes."""
        nan = float("nan")
        if "q_paper" not in sols:
            return dict(paper_frames=0.0, paper_dF=nan, paper_dF_over_F_max=nan,
                        paper_dacc=nan, paper_dpos=nan, paper_length=nan)
        q_paper, x_paper, points = self._paper
        sq, sx = sols["q_paper"], sols["x_paper"]
        both = (sq.status == "optimal") & (sx.status == "optimal")
        d = np.abs(sq.force - sx.force)[both]
        dF = float(np.max(d)) if d.size else nan
        dF_rel = float(np.max(d / fmax)) if d.size else nan
        exact = q_paper.points(points)  # the points as the smoothed angles move them
        meas = x_paper.points(points)
        dpos = float(np.max(np.abs(meas[0] - exact[0])))
        dacc = float(np.max(np.abs(meas[2] - exact[2])))
        length = 0.0  # distances between points of one segment: constant exactly
        for a in range(len(points)):
            for b in range(a + 1, len(points)):
                pa, pb = slice(2 * a, 2 * a + 2), slice(2 * b, 2 * b + 2)
                rigid = np.linalg.norm(exact[0][:, pa] - exact[0][:, pb], axis=1)
                if np.ptp(rigid) > 1e-9:
                    continue
                dist = np.linalg.norm(meas[0][:, pa] - meas[0][:, pb], axis=1)
                length = max(length, float(np.max(np.abs(dist - rigid[0]))))
        frames_paper = {"time_paper": sq.time}
        for i, name in enumerate(sq.muscle_names):
            frames_paper[f"F_{name}_q_paper"] = sq.force[:, i]
            frames_paper[f"F_{name}_x_paper"] = sx.force[:, i]
        if np.array_equal(sq.time, frames["time"]):  # the task's frames (else: numbers only)
            frames.update(frames_paper)
        metrics["two codes (markers in x, angles in q): max |F_q - F_x|"] = (dF, "N")
        metrics["two codes: max |x'' smoothed markers - x'' smoothed angles|"] = (dacc, "m/s^2")
        metrics["two codes: largest change of a segment's length (markers in x)"] = (
            1e3 * length, "mm"
        )
        return dict(paper_frames=float(both.sum()), paper_dF=dF, paper_dF_over_F_max=dF_rel,
                    paper_dacc=dacc, paper_dpos=dpos, paper_length=length)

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
