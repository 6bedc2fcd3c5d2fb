"""§6.1, Fig. 10: joint coordinates q (eq. 20) versus natural coordinates x (eq. 21)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.motion import Trajectory
from symbio.solve import solve_motion
from symbio.studies._common import (
    EQUAL_RTOL,
    Conclusion,
    StudyResult,
    f_max,
    figure_axes,
    fmt_num,
    infeasible,
    save_figure,
)


def coordinates_study(model: Model, traj: Trajectory) -> StudyResult:
    """Solve the p = 2 stress problem in joint and in natural coordinates and compare the
    forces of all muscles and the joint reactions frame by frame (exact differences)."""
    sq = solve_motion(model, traj, cost="stress", p=2, coords="joint")
    sx = solve_motion(model, traj, cost="stress", p=2, coords="natural")
    names = list(sq.muscle_names)
    fmax = f_max(model)
    diff = np.abs(sq.force - sx.force)
    frames: dict[str, np.ndarray] = {"time": sq.time}
    for i, m in enumerate(names):
        frames[f"F_{m}_q"] = sq.force[:, i]
        frames[f"F_{m}_x"] = sx.force[:, i]
        frames[f"dF_{m}"] = sq.force[:, i] - sx.force[:, i]
    rdiff = {}
    for j in sq.reactions:
        for c, axis in enumerate("xy"):
            frames[f"R_{j}_{axis}_q"] = sq.reactions[j][:, c]
            frames[f"R_{j}_{axis}_x"] = sx.reactions[j][:, c]
        rdiff[j] = float(np.nanmax(np.abs(sq.reactions[j] - sx.reactions[j])))
    max_per = np.nanmax(diff, axis=0)
    summary = {
        "muscle": names,
        "F_max_N": list(fmax),
        "peak_F_q_N": list(np.nanmax(sq.force, axis=0)),
        "max_abs_dF_N": list(max_per),
        "max_abs_dF_over_F_max": list(max_per / fmax),
    }
    worst = float(np.nanmax(max_per))
    worst_rel = float(np.nanmax(max_per / fmax))
    metrics: dict[str, tuple[float, str]] = {
        "max |F_q - F_x| (all muscles, all frames)": (worst, "N"),
        "max |F_q - F_x| / F_max": (worst_rel, ""),
        "variables optimized in q (sigma)": (float(len(names)), ""),
        "variables optimized in x (sigma and lambda)": (
            float(len(names) + np.shape(sx.problem.C_hat)[1]),
            "",
        ),
        "infeasible frames, q": (float(infeasible(sq)), "frames"),
        "infeasible frames, x": (float(infeasible(sx)), "frames"),
    }
    for j, v in rdiff.items():
        metrics[f"max |R_{j},q - R_{j},x|"] = (v, "N")
    ok = worst_rel < EQUAL_RTOL and infeasible(sq) == infeasible(sx) == 0
    conclusions = [
        Conclusion(
            "§6.1",
            "Joint (q) and natural (x) formulations give practically equivalent optimal muscle "
            "forces (Fig. 10)",
            f"max |F_q − F_x| = {fmt_num(worst, 'N')} ({fmt_num(worst_rel)} × F_max) over "
            f"{len(sq.time)} frames",
            "supported" if ok else "contradicted",
        ),
        Conclusion(
            "§6.1",
            "Joint reactions agree between the two formulations (from eq. 11 in q, from λ̂ in x)",
            ", ".join(f"max |ΔR_{j}| = {fmt_num(v, 'N')}" for j, v in rdiff.items()),
            "supported"
            if all(v < EQUAL_RTOL * float(np.max(fmax)) for v in rdiff.values())
            else "contradicted",
        ),
    ]

    def draw(out_dir: Path) -> list[Path]:
        show = [i for i in range(len(names)) if i < 6] or list(range(len(names)))
        fig, axes = figure_axes(2, height=3.2)
        for i in show:
            (line,) = axes[0].plot(sq.time, sq.force[:, i], lw=1.8, label=f"F{i + 1} ({names[i]})")
            axes[0].plot(
                sx.time, sx.force[:, i], ls="--", lw=1.2, color=line.get_color(), label="_nolegend_"
            )
            axes[1].semilogy(sq.time, np.maximum(diff[:, i], 1e-16), label=names[i])
        axes[0].set_ylabel("muscle force F [N]")
        axes[0].set_title("solid: joint coordinates q (eq. 20); dashed: natural coordinates x (21)")
        axes[0].legend(ncol=3, fontsize=8)
        axes[1].set_ylabel("|F_q − F_x| [N]")
        axes[1].set_xlabel("time t [s]")
        axes[1].set_title("exact difference (floored at 1e-16 N for the log scale)")
        axes[1].legend(ncol=6, fontsize=8)
        return [
            save_figure(
                fig,
                out_dir / "fig10_coordinates.png",
                "Fig. 10: muscle forces F1–F6 from q and x coordinates, stress cost p = 2",
            )
        ]

    return StudyResult(
        name="coordinates",
        title="joint vs natural coordinates, stress cost p = 2 (seed 004 §6.1, Fig. 10)",
        frames=frames,
        summary=summary,
        metrics=metrics,
        conclusions=conclusions,
        synthetic=sq.synthetic,
        draw=draw,
        notes=["units: time s, F N, R N (force on the child from the parent, global x, y)"],
    )
