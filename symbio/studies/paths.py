"""§6.2, Fig. 11: effective paths versus origin–insertion (straight-line) paths of m5, m6."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.motion import Trajectory
from symbio.solve import MotionSolution, solve_motion
from symbio.studies._common import (
    Conclusion,
    StudyResult,
    f_max,
    figure_axes,
    fmt_num,
    infeasible,
    save_figure,
)

#: A force change above this fraction of F_max counts as "very sensitive".
SENSITIVE_FRACTION = 0.05


def elbow_moment_arms(model: Model, sol: MotionSolution, joint: str = "E") -> np.ndarray:
    """(K, m) moment arm [m] of each muscle about ``joint``, read off the joint-coordinate
    problem: the generalized force of the child's absolute angle per unit stress is A·r."""
    child = next(
        i for i, s in enumerate(model.segments) if model.parent_joint(s.name).name == joint
    )
    pcsa = np.array([m.pcsa for m in model.muscles])
    B = np.asarray(sol.problem.B)
    return B[:, child, :] / pcsa


def paths_study(
    model_effective: Model,
    model_oi: Model,
    traj: Trajectory,
    muscles: Sequence[str] = ("m5", "m6"),
    joint: str = "E",
) -> StudyResult:
    """Solve the p = 2 stress problem with effective and with origin–insertion paths of
    ``muscles``; compare forces and count frames without a feasible solution."""
    se = solve_motion(model_effective, traj, cost="stress", p=2)
    so = solve_motion(model_oi, traj, cost="stress", p=2)
    names = list(se.muscle_names)
    if list(so.muscle_names) != names:
        raise ValueError("the two models must have the same muscles in the same order")
    fmax = f_max(model_effective)
    re_ = elbow_moment_arms(model_effective, se, joint)
    ro = elbow_moment_arms(model_oi, so, joint)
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
        frames[f"r_{joint}_{m}_effective"] = re_[:, i]
        frames[f"r_{joint}_{m}_oi"] = ro[:, i]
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
        f"min_r_{joint}_oi_mm": list(1e3 * np.min(np.abs(ro), axis=0)),
    }
    n_bad = infeasible(so)
    worst = int(np.nanargmax(max_d / fmax)) if np.isfinite(max_d).any() else 0
    rel = float(max_d[worst] / fmax[worst]) if np.isfinite(max_d).any() else float("nan")
    metrics: dict[str, tuple[float, str]] = {
        "infeasible frames, effective paths": (float(infeasible(se)), f"of {len(se.time)}"),
        "infeasible frames, origin-insertion paths": (float(n_bad), f"of {len(so.time)}"),
        f"largest force change ({names[worst]})": (float(max_d[worst]), "N"),
        "largest force change / F_max": (rel, ""),
    }
    for m in muscles:
        i = names.index(m)
        metrics[f"|r_{joint}| of {m}, origin-insertion, min over frames"] = (
            float(1e3 * np.min(np.abs(ro[:, i]))),
            "mm",
        )
        metrics[f"|r_{joint}| of {m}, effective, min over frames"] = (
            float(1e3 * np.min(np.abs(re_[:, i]))),
            "mm",
        )
    conclusions = [
        Conclusion(
            "§6.2",
            "Muscle force estimates are very sensitive to the muscle moment arms, i.e. to the "
            f"path model of {', '.join(muscles)}",
            f"largest change {fmt_num(float(max_d[worst]), 'N')} in {names[worst]} "
            f"({100 * rel:.1f} % of its F_max) on the {int(ok.sum())} frames both solve",
            "supported" if rel > SENSITIVE_FRACTION else "contradicted",
        ),
        Conclusion(
            "§6.2",
            f"With origin–insertion paths {', '.join(muscles)} cannot decelerate elbow flexion and "
            "the optimization has no feasible solution",
            f"{n_bad} of {len(so.time)} frames infeasible (min |r_{joint}| of "
            + ", ".join(
                f"{m} {1e3 * np.min(np.abs(ro[:, names.index(m)])):.1f} mm" for m in muscles
            )
            + ")",
            "supported"
            if n_bad > 0
            else "not reproduced on the synthetic task (the extensors keep a non-zero moment "
            "arm over the motion)",
        ),
    ]

    def draw(out_dir: Path) -> list[Path]:
        show = list(range(min(6, len(names))))
        fig, axes = figure_axes(3, height=2.8)
        for ax, sol, label in ((axes[0], se, "effective paths"), (axes[1], so, "origin–insertion")):
            for i in show:
                ax.plot(sol.time, sol.force[:, i], label=names[i])
            bad = sol.status != "optimal"
            if bad.any():
                ax.plot(sol.time[bad], np.zeros(bad.sum()), "kx", label="infeasible frame")
            ax.set_ylabel("muscle force F [N]")
            ax.set_title(f"{label} of {', '.join(muscles)} ({infeasible(sol)} infeasible frames)")
            ax.legend(ncol=4, fontsize=8)
        for m in muscles:
            i = names.index(m)
            (line,) = axes[2].plot(se.time, 1e3 * re_[:, i], label=f"{m} effective")
            axes[2].plot(so.time, 1e3 * ro[:, i], ls="--", color=line.get_color(), label=f"{m} OI")
        axes[2].axhline(0.0, color="0.6", lw=0.8)
        axes[2].set_ylabel(f"moment arm about {joint} [mm]")
        axes[2].set_xlabel("time t [s]")
        axes[2].set_title("moment arms (+ flexor, − extensor)")
        axes[2].legend(ncol=4, fontsize=8)
        return [
            save_figure(
                fig,
                out_dir / "fig11_paths.png",
                f"Fig. 11: effective vs origin–insertion paths of {', '.join(muscles)} (p = 2)",
            )
        ]

    return StudyResult(
        name="paths",
        title=f"effective vs origin-insertion paths of {', '.join(muscles)} (seed 004 §6.2, "
        "Fig. 11)",
        frames=frames,
        summary=summary,
        metrics=metrics,
        conclusions=conclusions,
        synthetic=se.synthetic,
        draw=draw,
        notes=[
            f"models {model_effective.name} (effective) and {model_oi.name} (origin-insertion)",
            "units: time s, F N, r m; F is NaN on frames without a feasible solution",
        ],
    )
