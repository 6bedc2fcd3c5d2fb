"""§6.4, Fig. 13: the cost function — stress p = 1…P, force and power costs, pseudoinverse."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.motion import Trajectory
from symbio.solve import MotionSolution, solve_motion
from symbio.studies._common import (
    EQUAL_RTOL,
    Conclusion,
    StudyResult,
    active_mask,
    f_max,
    figure_axes,
    fmt_num,
    infeasible,
    reaction_magnitude,
    save_figure,
)

#: A force change above this fraction of F_max counts as "considerable sensitivity".
SENSITIVE_FRACTION = 0.05


def _spread(values: list[np.ndarray]) -> np.ndarray:
    """Per frame (and column) max − min over the list."""
    st = np.stack(values)
    return np.nanmax(st, axis=0) - np.nanmin(st, axis=0)


def costs_study(model: Model, traj: Trajectory, P: int = 3, joint: str = "E") -> StudyResult:
    """Solve the stress cost for p = 1…P, the force (eq. 23) and power (24) costs at p = 2
    and the pseudoinverse (25); compare forces, the reaction at ``joint``, recruitment, and
    count the frames on which the pseudoinverse equals the p = 2 QP."""
    runs: dict[str, MotionSolution] = {}
    for p in range(1, P + 1):
        runs[f"stress_p{p}"] = solve_motion(model, traj, cost="stress", p=p)
    runs["force_p2"] = solve_motion(model, traj, cost="force", p=2)
    runs["power_p2"] = solve_motion(model, traj, cost="power", p=2)
    runs["pseudoinverse"] = solve_motion(model, traj, cost="pseudoinverse")
    ref = runs["stress_p2"]
    names = list(ref.muscle_names)
    fmax = f_max(model)
    frames: dict[str, np.ndarray] = {"time": ref.time}
    for key, sol in runs.items():
        frames[f"status_{key}"] = sol.status
        for i, m in enumerate(names):
            frames[f"F_{m}_{key}"] = sol.force[:, i]
        frames[f"R_{joint}_{key}"] = reaction_magnitude(sol, joint)
    recruited = {
        k: [names[i] for i in np.flatnonzero(active_mask(model, s).any(axis=0))]
        for k, s in runs.items()
    }
    summary: dict[str, list] = {"cost": list(runs)}
    summary["solver"] = [s.solution.solver for s in runs.values()]
    summary["infeasible_frames"] = [infeasible(s) for s in runs.values()]
    summary["muscles_above_lower_bound"] = [" ".join(recruited[k]) for k in runs]
    summary[f"peak_R_{joint}_N"] = [
        float(np.nanmax(reaction_magnitude(s, joint))) for s in runs.values()
    ]
    summary["max_abs_dF_vs_stress_p2_N"] = [
        float(np.nanmax(np.abs(s.force - ref.force))) for s in runs.values()
    ]
    summary["max_abs_dF_vs_stress_p2_over_F_max"] = [
        float(np.nanmax(np.abs(s.force - ref.force) / fmax)) for s in runs.values()
    ]
    for i, m in enumerate(names):
        summary[f"peak_F_{m}_N"] = [float(np.nanmax(s.force[:, i])) for s in runs.values()]

    # recruitment p = 1 versus p = 2
    a1 = active_mask(model, runs["stress_p1"])
    a2 = active_mask(model, ref)
    frames_diff_set = int(np.sum(np.any(a1 != a2, axis=1)))
    only2 = [n for n in recruited["stress_p2"] if n not in recruited["stress_p1"]]
    # variation across p = 1…P: the reaction vs the muscle forces (relative to their peaks)
    p_keys = [f"stress_p{p}" for p in range(1, P + 1)]
    r_spread = _spread([reaction_magnitude(runs[k], joint) for k in p_keys])
    r_peak = float(np.nanmax(reaction_magnitude(ref, joint)))
    r_rel = float(np.nanmax(r_spread)) / r_peak
    f_spread = _spread([runs[k].force for k in p_keys])
    f_peak = np.nanmax(np.stack([runs[k].force for k in p_keys]), axis=(0, 1))
    f_rel_per = np.nanmax(f_spread, axis=0) / np.maximum(f_peak, 1e-12)
    iw = int(np.nanargmax(f_rel_per))
    # other costs (23), (24) versus (22) p = 2
    other = {
        k: float(np.nanmax(np.abs(runs[k].force - ref.force) / fmax))
        for k in ("force_p2", "power_p2")
    }
    # pseudoinverse versus the p = 2 QP
    dpi = np.abs(runs["pseudoinverse"].force - ref.force) / fmax
    per_frame = np.nanmax(dpi, axis=1)
    both = (runs["pseudoinverse"].status == "optimal") & (ref.status == "optimal")
    n_equal = int(np.sum(both & (per_frame < EQUAL_RTOL)))
    pi_max = float(np.nanmax(np.abs(runs["pseudoinverse"].force - ref.force)))
    frames["pseudoinverse_equals_qp"] = both & (per_frame < EQUAL_RTOL)
    K = len(ref.time)
    metrics: dict[str, tuple[float, str]] = {
        "muscles above lower bound, p = 1": (
            float(len(recruited["stress_p1"])),
            f"({' '.join(recruited['stress_p1'])})",
        ),
        "muscles above lower bound, p = 2": (
            float(len(recruited["stress_p2"])),
            f"({' '.join(recruited['stress_p2'])})",
        ),
        "frames whose active set differs, p = 1 vs 2": (float(frames_diff_set), f"of {K}"),
        f"spread of |R_{joint}| over p = 1..{P} / peak |R_{joint}|": (r_rel, ""),
        f"spread of F over p = 1..{P} / peak F, largest ({names[iw]})": (float(f_rel_per[iw]), ""),
        "max |F_force - F_stress| / F_max (p = 2)": (other["force_p2"], ""),
        "max |F_power - F_stress| / F_max (p = 2)": (other["power_p2"], ""),
        "frames pseudoinverse == QP (1e-6 F_max)": (float(n_equal), f"of {K}"),
        "max |F_pinv - F_QP|": (pi_max, "N"),
    }
    conclusions = [
        Conclusion(
            "§6.4",
            "p = 1 (linear) recruits a different set of muscles than p = 2, 3, where other "
            "muscles are recruited as well",
            f"above σ_min: p = 1 {{{', '.join(recruited['stress_p1'])}}}, p = 2 "
            f"{{{', '.join(recruited['stress_p2'])}}}; active set differs on "
            f"{frames_diff_set} of {K} frames",
            "supported"
            if only2 and set(recruited["stress_p1"]) != set(recruited["stress_p2"])
            else ("partly supported" if frames_diff_set else "contradicted"),
        ),
        Conclusion(
            "§6.4",
            f"The reaction in joint {joint} does not change considerably across p = 1, 2, 3",
            f"spread of |R_{joint}| = {100 * r_rel:.1f} % of its peak "
            f"({fmt_num(float(np.nanmax(r_spread)), 'N')}) vs up to "
            f"{100 * f_rel_per[iw]:.0f} % for the muscle forces ({names[iw]})",
            "supported" if r_rel < 0.5 * f_rel_per[iw] else "contradicted",
        ),
        Conclusion(
            "§6.4",
            "The force (23) and power (24) costs give considerably different results",
            f"max |ΔF| vs stress p = 2: force cost {100 * other['force_p2']:.1f} %, power cost "
            f"{100 * other['power_p2']:.1f} % of F_max",
            "supported"
            if min(other.values()) > SENSITIVE_FRACTION
            else (
                "partly supported" if max(other.values()) > SENSITIVE_FRACTION else "contradicted"
            ),
        ),
        Conclusion(
            "§6.4",
            "The pseudoinverse (25) with bound post-processing is identical to the p = 2 stress "
            "optimum",
            f"equal (to {EQUAL_RTOL:g} F_max) on {n_equal} of {K} frames; max |ΔF| = "
            f"{fmt_num(pi_max, 'N')}",
            "supported" if n_equal == K else ("partly supported" if n_equal else "contradicted"),
        ),
    ]

    def draw(out_dir: Path) -> list[Path]:
        show = [n for n in ("m3", "m4", "m5") if n in names] or names[:3]
        fig, axes = figure_axes(len(show) + 1, height=2.4)
        styles = {
            "stress_p1": "-",
            "stress_p2": "-",
            "stress_p3": "-",
            "force_p2": "--",
            "power_p2": "-.",
            "pseudoinverse": ":",
        }
        for ax, m in zip(axes, show, strict=False):
            i = names.index(m)
            for k, sol in runs.items():
                ax.plot(sol.time, sol.force[:, i], ls=styles.get(k, "-"), label=k)
            ax.set_ylabel(f"F of {m} [N]")
            ax.set_title(f"muscle {m}")
        axes[0].legend(ncol=3, fontsize=8)
        for k, sol in runs.items():
            axes[-1].plot(sol.time, reaction_magnitude(sol, joint), ls=styles.get(k, "-"), label=k)
        axes[-1].set_ylabel(f"|R_{joint}| [N]")
        axes[-1].set_title(f"reaction magnitude in joint {joint}")
        axes[-1].set_xlabel("time t [s]")
        axes[-1].legend(ncol=3, fontsize=8)
        return [
            save_figure(
                fig,
                out_dir / "fig13_costs.png",
                f"Fig. 13: cost functions (stress p = 1..{P}, force, power, pseudoinverse)",
            )
        ]

    return StudyResult(
        name="costs",
        title=f"cost functions: stress p = 1..{P}, force and power p = 2, pseudoinverse "
        "(seed 004 §6.4, Fig. 13)",
        frames=frames,
        summary=summary,
        metrics=metrics,
        conclusions=conclusions,
        synthetic=ref.synthetic,
        draw=draw,
        notes=[
            f"units: time s, F N, R_{joint} N (magnitude); active = sigma > sigma_min + "
            "1e-3 (sigma_max - sigma_min)"
        ],
    )
