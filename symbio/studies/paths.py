"""§6.2, Fig. 11: the muscles' path models — the model's paths (effective paths in the
paper) against an origin–insertion variant (straight lines, Fig. 2). The variant is
declared as the path replacements that turn the model into the given one, so the muscles
compared, the joints they cross and the figure panels all come from the models."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.model.processor import ModelProcessor, ReplacePath
from symbio.motion import Trajectory
from symbio.solve import MotionSolution
from symbio.studies.base import Measurements, Run, Study, StudyResult
from symbio.studies.criteria import (
    Above,
    And,
    Criterion,
    NonZero,
    Premise,
    Restated,
    threshold,
)
from symbio.studies.figures import figure_axes, save_figure
from symbio.studies.measures import f_max, infeasible, joint_capacity, moment_arms
from symbio.studies.tables import fmt_num


class PathsError(ValueError):
    """The two models cannot be compared path by path."""


def path_replacements(model: Model, other: Model) -> ModelProcessor:
    """The :class:`ReplacePath` operations that give ``model`` the paths of ``other``
    (the muscles whose paths differ), with everything else checked to be equal."""
    names = [m.name for m in model.muscles]
    if [m.name for m in other.muscles] != names:
        raise PathsError("the two models must have the same muscles in the same order")
    ops = tuple(
        ReplacePath(m.name, o.path.to_document())
        for m, o in zip(model.muscles, other.muscles, strict=True)
        if m.path != o.path
    )
    if not ops:
        raise PathsError(f"models '{model.name}' and '{other.name}' have the same muscle paths")
    return ModelProcessor(ops)


class PathsStudy(Study):
    """The p = 2 stress problem with the model's paths and with ``other``'s paths."""

    name = "paths"
    criteria = (
        Criterion(
            "§6.2",
            "Muscle force estimates are very sensitive to the muscle moment arms, i.e. to the "
            "path model of {muscles}",
            "largest change {max_dF_text} in {worst_muscle} ({max_dF_percent:.1f} % of its "
            "F_max) on the {frames_both_solved:.0f} frames both solve",
            Above("max_dF_over_F_max", "sensitive"),
            Premise(
                And((NonZero("frames_both_solved"), NonZero("frames_changed_direction_demanded"))),
                "the task never needs the torque {muscles} give, or no frame has a solution "
                "with both paths: {demand_text}; {frames_both_solved:.0f} frames solved with both",
            ),
            key="sensitive",
        ),
        Criterion(
            "§6.2",
            "With origin–insertion paths {muscles} cannot decelerate the motion and the "
            "optimization has no feasible solution",
            "{infeasible_oi:.0f} of {frames:.0f} frames infeasible, {infeasible_explained:.0f} "
            "of them beyond a joint's capacity (worst: {capacity_text}); {lever_text}",
            NonZero("infeasible_oi"),
            Premise(
                NonZero("frames_lever_lost_under_demand"),
                "no frame needs torque at a joint in a direction whose muscles lose their lever "
                "with origin-insertion paths: {demand_text}",
            ),
            key="infeasible",
        ),
    )

    final = (
        Restated(
            "§7",
            "sensitive",
            "Force sharing is very sensitive to the path model near the joints (effective "
            "paths, non-vanishing moment arms)",
        ),
    )

    def __init__(self, other: Model) -> None:
        self.other = other
        self.changes: ModelProcessor | None = None

    @property
    def title(self) -> str:
        muscles = ", ".join(op.muscle for op in (self.changes.operations if self.changes else ()))
        return f"model paths vs origin-insertion paths of {muscles} (seed 004 §6.2, Fig. 11)"

    def variants(self, model: Model) -> dict[str, ModelProcessor]:
        self.changes = path_replacements(model, self.other)
        return {"model": ModelProcessor(), "oi": self.changes}

    def runs(self, model: Model) -> list[Run]:
        return [Run("effective"), Run("oi", variant="oi")]

    def measure(self, models, sols, traj: Trajectory) -> Measurements:
        model, oi_model = models["model"], models["oi"]
        se, so = sols["effective"], sols["oi"]
        names = list(se.muscle_names)
        muscles = [op.muscle for op in self.changes.operations]
        joints = [
            j.name
            for j in model.joints
            if any(j.name in oi_model.crossed_joints(m) for m in muscles)
        ]
        fmax = f_max(model, se)
        arms_e, arms_o = moment_arms(model, traj), moment_arms(oi_model, traj)
        jindex = {j.name: k for k, j in enumerate(model.joints)}
        frames: dict[str, np.ndarray] = {
            "time": se.time,
            "status_effective": se.status,
            "status_oi": so.status,
            "residual_oi": so.residual,
        }
        for i, m in enumerate(names):
            frames[f"F_{m}_effective"] = se.force[:, i]
            frames[f"F_{m}_oi"] = so.force[:, i]
        for m in muscles:
            i = names.index(m)
            for j in joints:
                frames[f"r_{j}_{m}_effective"] = arms_e[:, jindex[j], i]
                frames[f"r_{j}_{m}_oi"] = arms_o[:, jindex[j], i]
        ok = (se.status == "optimal") & (so.status == "optimal")
        d = np.abs(se.force - so.force)[ok]
        max_d = np.max(d, axis=0) if d.size else np.full(len(names), np.nan)
        summary = {
            "muscle": names,
            "path_changed": [m in muscles for m in names],
            "peak_F_effective_N": list(np.nanmax(se.force, axis=0)),
            "peak_F_oi_N": list(np.nanmax(so.force, axis=0)) if ok.any() else [np.nan] * len(names),
            "max_abs_dF_N": list(max_d),
            "max_abs_dF_over_F_max": list(max_d / fmax),
        }
        for j in joints:
            summary[f"min_abs_r_{j}_oi_mm"] = [
                float(1e3 * np.min(np.abs(arms_o[:, jindex[j], i]))) for i in range(len(names))
            ]
        n_bad = infeasible(so)
        worst = int(np.nanargmax(max_d / fmax)) if np.isfinite(max_d).any() else 0
        rel = float(max_d[worst] / fmax[worst]) if np.isfinite(max_d).any() else float("nan")
        crossing = [
            (m, j) for m in muscles for j in joints if j in oi_model.crossed_joints(m)
        ]
        min_oi = {
            (m, j): float(np.min(np.abs(arms_o[:, jindex[j], names.index(m)])))
            for m, j in crossing
        }
        min_e = {
            (m, j): float(np.min(np.abs(arms_e[:, jindex[j], names.index(m)])))
            for m, j in crossing
        }
        metrics: dict[str, tuple[float, str]] = {
            "infeasible frames, model paths": (float(infeasible(se)), f"of {len(se.time)}"),
            "infeasible frames, origin-insertion paths": (float(n_bad), f"of {len(so.time)}"),
            f"largest force change ({names[worst]})": (float(max_d[worst]), "N"),
            "largest force change / F_max": (rel, ""),
        }
        for m, j in crossing:
            metrics[f"|r_{j}| of {m}, origin-insertion, min over frames"] = (
                1e3 * min_oi[(m, j)],
                "mm",
            )
            metrics[f"|r_{j}| of {m}, model path, min over frames"] = (1e3 * min_e[(m, j)], "mm")
        min_abs = min(min_oi.values()) if min_oi else np.nan
        cap_e, cap_o = joint_capacity(model, traj), joint_capacity(oi_model, traj)
        testable, demanded, demand_text = _lost_levers_under_demand(
            model, traj, muscles, joints, arms_e, arms_o, jindex, cap_e.demand
        )
        bad = so.status != "optimal"
        out_of_reach = cap_o.exceeded.any(axis=1)
        explained = bad & out_of_reach
        for j, name in enumerate(cap_o.names):
            frames[f"demand_{name}"] = cap_e.demand[:, j]
            frames[f"capacity_flexor_{name}_effective"] = cap_e.flexor[:, j]
            frames[f"capacity_extensor_{name}_effective"] = cap_e.extensor[:, j]
            frames[f"capacity_flexor_{name}_oi"] = cap_o.flexor[:, j]
            frames[f"capacity_extensor_{name}_oi"] = cap_o.extensor[:, j]
        metrics["infeasible frames with oi paths whose demand exceeds a joint's capacity"] = (
            float(explained.sum()),
            f"of {int(bad.sum())}",
        )
        worst_k = int(np.argmax(np.abs(cap_o.shortfall).max(axis=1))) if explained.any() else -1
        if worst_k >= 0:
            metrics[f"largest capacity shortfall with oi paths (t = {so.time[worst_k]:.3g} s)"] = (
                float(np.abs(cap_o.shortfall[worst_k]).max()),
                "N·m",
            )
        values = {
            "max_dF_over_F_max": rel,
            "max_dF_percent": 100 * rel,
            "frames_both_solved": float(ok.sum()),
            "infeasible_oi": float(n_bad),
            "frames": float(len(so.time)),
            "min_abs_arm_oi": min_abs,
            "min_abs_arm_oi_mm": 1e3 * min_abs,
            "frames_lever_lost_under_demand": float(testable.sum()),
            "frames_changed_direction_demanded": float(demanded.sum()),
            "infeasible_explained": float(explained.sum()),
        }
        context = {
            "muscles": ", ".join(muscles),
            "joints": ", ".join(joints),
            "worst_muscle": names[worst],
            "max_dF_text": fmt_num(float(max_d[worst]), "N"),
            "demand_text": demand_text,
            "capacity_text": (
                cap_o.explain(worst_k) if worst_k >= 0 else "no demand beyond a joint's capacity"
            ),
            "lever_text": "min |r| with origin-insertion paths: "
            + ", ".join(f"{m} about {j} {1e3 * v:.1f} mm" for (m, j), v in min_oi.items()),
        }
        notes = [
            f"models {model.name} (model paths) and {self.other.name} (origin-insertion paths "
            f"of {', '.join(muscles)})",
            "units: time s, F N, r m; F is NaN on frames without a feasible solution",
        ]
        self._arms = (arms_e, arms_o, muscles, joints, jindex)
        self._capacity = (cap_e, cap_o)
        return Measurements(frames, summary, metrics, values, context, notes)

    def draw(self, m: Measurements, sols: dict[str, MotionSolution], out_dir: Path):
        se, so = sols["effective"], sols["oi"]
        names = list(se.muscle_names)
        arms_e, arms_o, muscles, joints, jindex = self._arms
        fig, axes = figure_axes(3, height=2.8)
        for ax, sol, label in ((axes[0], se, "model paths"), (axes[1], so, "origin–insertion")):
            for i, name in enumerate(names):
                ax.plot(sol.time, sol.force[:, i], label=name)
            bad = sol.status != "optimal"
            if bad.any():
                ax.plot(sol.time[bad], np.zeros(bad.sum()), "kx", label="infeasible frame")
            ax.set_ylabel("muscle force F [N]")
            ax.set_title(f"{label} of {', '.join(muscles)} ({infeasible(sol)} infeasible frames)")
            ax.legend(ncol=5, fontsize=7)
        for mu in muscles:
            i = names.index(mu)
            for j in joints:
                (line,) = axes[2].plot(
                    se.time, 1e3 * arms_e[:, jindex[j], i], label=f"{mu} about {j}, model"
                )
                axes[2].plot(
                    so.time, 1e3 * arms_o[:, jindex[j], i], ls="--", color=line.get_color(),
                    label=f"{mu} about {j}, OI",
                )
        axes[2].axhline(0.0, color="0.6", lw=0.8)
        axes[2].set_ylabel("moment arm [mm]")
        axes[2].set_xlabel("time t [s]")
        axes[2].set_title("moment arms (+ flexor, − extensor)")
        axes[2].legend(ncol=4, fontsize=7)
        first = save_figure(
            fig,
            out_dir / "fig11_paths.png",
            f"Fig. 11: model vs origin–insertion paths of {', '.join(muscles)} (p = 2)",
            synthetic=se.synthetic,
        )
        return [first, self._draw_capacity(se, so, out_dir)]

    def _draw_capacity(self, se: MotionSolution, so: MotionSolution, out_dir: Path) -> Path:
        """Demand against capacity: per joint the torque the motion needs and the range the
        muscles can give within their bounds, with the model's and the origin–insertion
        paths; infeasible frames marked."""
        cap_e, cap_o = self._capacity
        fig, axes = figure_axes(len(cap_e.names), height=2.6)
        t = se.time
        bad = so.status != "optimal"
        for j, (ax, name) in enumerate(zip(axes, cap_e.names, strict=True)):
            ax.fill_between(t, cap_e.extensor[:, j], cap_e.flexor[:, j], color="0.85",
                            label="capacity, model paths")
            ax.plot(t, cap_o.flexor[:, j], "--", color="C1", label="capacity, origin–insertion")
            ax.plot(t, cap_o.extensor[:, j], "--", color="C1", label="_nolegend_")
            ax.plot(t, cap_e.demand[:, j], color="k", lw=1.6, label="demand (inverse dynamics)")
            if bad.any():
                ax.plot(t[bad], cap_e.demand[bad, j], "rx", ms=4,
                        label="infeasible with origin–insertion")
            ax.axhline(0.0, color="0.6", lw=0.8)
            ax.set_ylabel(f"torque at {name} [N·m]")
            ax.set_title(f"joint {name}: + flexor, − extensor")
        axes[0].legend(ncol=2, fontsize=7)
        axes[-1].set_xlabel("time t [s]")
        return save_figure(
            fig,
            out_dir / "fig11_capacity.png",
            "Demand against capacity: the torque each joint needs and what the muscles can give",
            synthetic=se.synthetic,
        )


def _lost_levers_under_demand(model, traj, muscles, joints, arms_e, arms_o, jindex, demand):
    """Frames on which the claim can be tested: some joint J needs torque in a direction s
    (s·τ_J > 0, τ the joint-angle inverse dynamics of the motion, ``demand`` (K, joints))
    that changed muscles give with the model's paths (s·r > lost_lever) while every one of
    them has, with the origin–insertion paths, a lever below lost_lever. Returns the (K,)
    mask, the (K,) mask of frames that need torque in a direction the changed muscles give
    (with the model's paths) and a sentence per (joint, direction) saying what the task
    needs."""
    lever = threshold("lost_lever")
    t = traj.for_model(model)
    column = {j: k for k, j in enumerate(t.joint_names)}
    names = [m.name for m in model.muscles]
    changed = [names.index(m) for m in muscles]
    testable = np.zeros(len(t), bool)
    demanded = np.zeros(len(t), bool)
    parts = []
    for j in joints:
        r_e, r_o = arms_e[:, jindex[j], :], arms_o[:, jindex[j], :]
        for sign, word in ((1.0, "flexor"), (-1.0, "extensor")):
            serving = [i for i in changed if np.any(sign * r_e[:, i] > lever)]
            if not serving:
                continue
            need = sign * demand[:, column[j]] > 0
            lost = np.all(sign * r_o[:, serving] < lever, axis=1)
            hit = need & lost
            testable |= hit
            demanded |= need
            who = ", ".join(names[i] for i in serving)
            parts.append(
                f"{j} {word} torque needed on {int(need.sum())} of {len(t)} frames, on "
                f"{int(hit.sum())} of them {who} keep less than {1e3 * lever:g} mm of lever "
                "with origin-insertion paths"
            )
    return testable, demanded, "; ".join(parts) or "the changed paths act at no joint"


def paths_study(model_effective: Model, model_oi: Model, traj: Trajectory) -> StudyResult:
    """Solve the p = 2 stress problem with the model's paths and with the other model's
    paths (origin–insertion); compare forces and count frames without a feasible solution."""
    return PathsStudy(model_oi).run(model_effective, traj)
