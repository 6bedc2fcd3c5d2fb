"""§6.3, Fig. 12: one muscle decomposed into k identical sub-muscles."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model, split_muscle
from symbio.model.operations import PcsaSharing
from symbio.motion import Trajectory
from symbio.solve import solve_motion
from symbio.studies._common import (
    Conclusion,
    StudyResult,
    active_mask,
    f_max,
    figure_axes,
    fmt_num,
    infeasible,
    save_figure,
)


def decomposition_study(
    model: Model,
    traj: Trajectory,
    muscle: str = "m4",
    into: int = 2,
    pcsa: PcsaSharing | list[float] = "divide",
    p: float = 2.0,
) -> StudyResult:
    """Split ``muscle`` into ``into`` sub-muscles (:func:`~symbio.model.split_muscle`),
    solve the stress cost of power ``p`` with both models, and compare the sum of the
    sub-muscle forces with the original's force frame by frame; rank the other muscles by
    how much force they take up."""
    split = split_muscle(model, muscle, into, pcsa=pcsa)
    s0 = solve_motion(model, traj, cost="stress", p=p)
    s1 = solve_motion(split, traj, cost="stress", p=p)
    names0 = list(s0.muscle_names)
    names1 = list(s1.muscle_names)
    subs = [n for n in names1 if n not in names0]
    i0 = names0.index(muscle)
    f_orig = s0.force[:, i0]
    f_sum = np.sum(s1.force[:, [names1.index(n) for n in subs]], axis=1)
    active = active_mask(model, s0)[:, i0] & (s0.status == "optimal") & (s1.status == "optimal")
    others = [n for n in names0 if n != muscle]
    frames: dict[str, np.ndarray] = {
        "time": s0.time,
        f"F_{muscle}_original": f_orig,
        f"F_{muscle}_sum_of_subs": f_sum,
        f"{muscle}_active": active,
    }
    for n in subs:
        frames[f"F_{n}"] = s1.force[:, names1.index(n)]
    dF = {}
    for n in others:
        a, b = s0.force[:, names0.index(n)], s1.force[:, names1.index(n)]
        frames[f"F_{n}_original_model"] = a
        frames[f"F_{n}_split_model"] = b
        dF[n] = b - a
    fmax = dict(zip(names0, f_max(model), strict=True))
    rank = sorted(others, key=lambda n: -float(np.nanmax(np.abs(dF[n]))))
    summary = {
        "muscle": rank,
        "max_increase_N": [float(np.nanmax(dF[n])) for n in rank],
        "max_decrease_N": [float(-np.nanmin(dF[n])) for n in rank],
        "mean_change_N": [float(np.nanmean(dF[n])) for n in rank],
        "max_abs_change_over_F_max": [float(np.nanmax(np.abs(dF[n])) / fmax[n]) for n in rank],
    }
    n_act = int(active.sum())
    below = int(np.sum(f_sum[active] < f_orig[active]))
    shortfall = f_orig - f_sum
    max_short = float(np.nanmax(np.where(active, shortfall, np.nan))) if n_act else np.nan
    rel_short = (
        float(np.nanmax(np.where(active, shortfall / np.maximum(f_orig, 1e-12), np.nan)))
        if n_act
        else np.nan
    )
    takers = [n for n in rank if np.nanmax(dF[n]) > 1e-6 * fmax[n]]
    metrics: dict[str, tuple[float, str]] = {
        f"frames with {muscle} active (sigma > sigma_min)": (float(n_act), f"of {len(s0.time)}"),
        f"active frames with sum of sub-muscles < {muscle}": (float(below), f"of {n_act}"),
        f"largest shortfall {muscle} - sum": (max_short, "N"),
        "largest shortfall relative to the original's force": (rel_short, ""),
        "infeasible frames, original / split": (float(infeasible(s0)), f"/ {infeasible(s1)}"),
    }
    for n in takers[:3]:
        metrics[f"largest increase of {n}"] = (float(np.nanmax(dF[n])), "N")
    sharing = pcsa if isinstance(pcsa, str) else "fractions " + ", ".join(map(str, pcsa))
    conclusions = [
        Conclusion(
            "§6.3",
            f"With p = {p:g} the sum of the sub-muscle forces of {muscle} is smaller than the "
            f"force of {muscle} in the original model",
            f"{below} of {n_act} active frames; largest shortfall {fmt_num(max_short, 'N')} "
            f"({100 * rel_short:.1f} % of the original's force), PCSA sharing '{sharing}'",
            "supported"
            if n_act and below == n_act
            else ("partly supported" if below else "contradicted"),
        ),
        Conclusion(
            "§6.3",
            "The reduced effort is compensated by increased effort of the muscles with a similar "
            "role",
            "increase: "
            + (
                ", ".join(f"{n} +{fmt_num(float(np.nanmax(dF[n])), 'N')}" for n in takers[:4])
                if takers
                else "none"
            ),
            "supported" if takers else "contradicted",
        ),
    ]

    def draw(out_dir: Path) -> list[Path]:
        fig, axes = figure_axes(2, height=3.0)
        axes[0].plot(s0.time, f_orig, lw=2, label=f"{muscle}, {len(names0)}-muscle model")
        axes[0].plot(s1.time, f_sum, lw=2, ls="--", label=f"sum of {', '.join(subs)}")
        for n in subs:
            axes[0].plot(s1.time, s1.force[:, names1.index(n)], lw=1, ls=":", label=n)
        axes[0].set_ylabel("muscle force F [N]")
        axes[0].set_title(f"{muscle} split into {into} sub-muscles (PCSA '{sharing}'), p = {p:g}")
        axes[0].legend(fontsize=8)
        for n in rank[:5]:
            axes[1].plot(s0.time, dF[n], label=n)
        axes[1].axhline(0.0, color="0.6", lw=0.8)
        axes[1].set_ylabel("ΔF, split − original [N]")
        axes[1].set_xlabel("time t [s]")
        axes[1].set_title("change in the other muscles' forces (largest five)")
        axes[1].legend(ncol=5, fontsize=8)
        return [
            save_figure(
                fig,
                out_dir / "fig12_decomposition.png",
                f"Fig. 12: decomposition of {muscle} into {into} identical sub-muscles",
            )
        ]

    return StudyResult(
        name="decomposition",
        title=f"{muscle} split into {into} sub-muscles, PCSA '{sharing}', stress cost p = {p:g} "
        "(seed 004 §6.3, Fig. 12)",
        frames=frames,
        summary=summary,
        metrics=metrics,
        conclusions=conclusions,
        synthetic=s0.synthetic,
        draw=draw,
        notes=["units: time s, F N; summary ranks the other muscles by max |change|"],
    )
