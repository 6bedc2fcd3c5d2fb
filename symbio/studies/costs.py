"""§6.4, Fig. 13: the cost function — stress p = 1…P, force and power costs, pseudoinverse."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.motion import Trajectory
from symbio.optimize import Cost
from symbio.solve import MotionSolution
from symbio.studies.base import Measurements, Run, Study, StudyResult
from symbio.studies.criteria import (
    Above,
    AllOf,
    And,
    Below,
    Criterion,
    NonZero,
    Premise,
    Restated,
    Tiered,
    threshold,
)
from symbio.studies.figures import figure_axes, save_figure
from symbio.studies.measures import (
    active_mask,
    busiest_joint,
    f_max,
    infeasible,
    reaction_magnitude,
)
from symbio.studies.tables import fmt_num


def _short(x: float) -> str:
    """1e-06 → 1e-6."""
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e+")


def _spread(values: list[np.ndarray]) -> np.ndarray:
    """Per frame (and column) max − min over the list."""
    st = np.stack(values)
    return np.nanmax(st, axis=0) - np.nanmin(st, axis=0)


#: why the pseudoinverse claims are not judged: no frames, or no pseudoinverse run (a
#: physiological study leaves eq. 25 out: it solves for stresses)
PINV_ABSENT = ("no frames, or the pseudoinverse (25) was not run (it solves for stresses: "
               "a study with Hill-type muscles has no pseudoinverse)")


class CostsStudy(Study):
    """The stress cost for p = 1…P, the force (eq. 23) and power (24) costs at p = 2 and
    the pseudoinverse (25): forces, the reaction at ``joint`` (default: the joint most
    muscles cross), recruitment, and the frames on which the pseudoinverse equals the QP."""

    name = "costs"
    criteria = (
        Criterion(
            "§6.4",
            "p = 1 (linear) recruits a different set of muscles than p = 2, 3, where other "
            "muscles are recruited as well",
            "above σ_min: p = 1 {{{recruited_p1}}}, p = 2 {{{recruited_p2}}}; active set "
            "differs on {frames_active_set_differs:.0f} of {frames:.0f} frames",
            Tiered(
                And((NonZero("only_in_p2"), NonZero("recruitment_differs"))),
                NonZero("frames_active_set_differs"),
            ),
            key="recruitment",
        ),
        Criterion(
            "§6.4",
            "The reaction in joint {joint} does not change considerably across p = 1…{P}",
            "largest spread of |R_{joint}| over p = 1…{P}: {reaction_local_percent:.0f} % of "
            "its local value ({reaction_local_text}); {reaction_spread_percent:.1f} % of its "
            "peak",
            Below("reaction_local_spread", "steady_reaction"),
            Premise(NonZero("reaction_frames"), "{joint} carries no reaction on any frame"),
            key="reaction",
        ),
        Criterion(
            "§6.4",
            "The force (23) and power (24) costs give considerably different results",
            "max |ΔF| vs stress p = 2: force cost {force_cost_percent:.1f} %, power cost "
            "{power_cost_percent:.1f} % of F_max (regularized, ε = {epsilon_text}; as written, "
            "{power_raw_percent:.1f} %, its forces undetermined on {power_undetermined:.0f} "
            "of {frames:.0f} frames; {power_determined_percent:.1f} % on the others)",
            Tiered(
                Above("smaller_cost_change", "sensitive"), Above("larger_cost_change", "sensitive")
            ),
            key="cost_sensitive",
        ),
        Criterion(
            "§6.4",
            "The pseudoinverse (25) with bound post-processing is identical to the p = 2 stress "
            "optimum — post-processing as the paper describes it (clipped muscles stay "
            "clipped)",
            "equal (to {equal_text} F_max) on {pinv_equal:.0f} of {frames:.0f} frames; "
            "max |ΔF| = {pinv_max_text}",
            AllOf("pinv_equal", "frames"),
            Premise(NonZero("pinv_frames"), PINV_ABSENT),
            key="pinv",
        ),
        Criterion(
            "§6.4",
            "The same, with post-processing that releases clipped muscles until the bounds "
            "and the equations hold",
            "equal (to {equal_text} F_max) on {pinv_release_equal:.0f} of {frames:.0f} "
            "frames; max |ΔF| = {pinv_release_max_text}",
            AllOf("pinv_release_equal", "frames"),
            Premise(NonZero("pinv_frames"), PINV_ABSENT),
            key="pinv_release",
        ),
    )

    final = (
        Restated(
            "§7",
            "cost_sensitive",
            "The choice of the cost function is of great importance",
            also=("recruitment", "recruitment p = 1 vs p = 2"),
        ),
    )

    def __init__(
        self, P: int = 3, joint: str | None = None, regularization: float = 1e-3
    ) -> None:
        if int(P) != P or P < 1:
            raise ValueError(f"P must be a positive integer, got {P!r}")
        self.P, self.joint = int(P), joint
        self.power = Cost("power", 2.0, regularization=regularization)

    @property
    def title(self) -> str:
        return (
            f"cost functions: stress p = 1..{self.P}, force and power p = 2, pseudoinverse "
            "as the paper post-processes it and with release (seed 004 §6.4, Fig. 13)"
        )

    def runs(self, model: Model) -> list[Run]:
        runs = [Run(f"stress_p{p}", p=p) for p in range(1, self.P + 1)]
        runs += [
            Run("force_p2", cost="force"),
            Run("power_p2", cost="power"),
            Run("power_p2_regularized", cost=self.power),
        ]
        return runs + [
            Run("pseudoinverse", cost="pseudoinverse"),
            Run("pseudoinverse_release", cost="pseudoinverse_release"),
        ]

    def measure(self, models, sols, traj: Trajectory) -> Measurements:
        model = models["model"]
        joint = self.joint or busiest_joint(model)
        if joint not in {j.name for j in model.joints}:
            raise ValueError(f"joint {joint!r}: model '{model.name}' has no such joint")
        self.joint = joint
        runs = sols
        ref = runs["stress_p2"] if "stress_p2" in runs else runs["stress_p1"]
        names = list(ref.muscle_names)
        fmax = f_max(model, ref)
        frames: dict[str, np.ndarray] = {"time": ref.time}
        for key, sol in runs.items():
            frames[f"status_{key}"] = sol.status
            for i, m in enumerate(names):
                frames[f"F_{m}_{key}"] = sol.force[:, i]
            for j in sol.reactions:
                frames[f"R_{j}_{key}"] = reaction_magnitude(sol, j)
        recruited = {
            k: [names[i] for i in np.flatnonzero(active_mask(model, s).any(axis=0))]
            for k, s in runs.items()
        }
        summary: dict[str, list] = {"cost": list(runs)}
        summary["solver"] = [s.solution.solver for s in runs.values()]
        summary["infeasible_frames"] = [infeasible(s) for s in runs.values()]
        summary["muscles_above_lower_bound"] = [" ".join(recruited[k]) for k in runs]
        for j in ref.reactions:
            summary[f"peak_R_{j}_N"] = [
                float(np.nanmax(reaction_magnitude(s, j))) for s in runs.values()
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
        only2 = [n for n in recruited.get("stress_p2", []) if n not in recruited["stress_p1"]]
        # variation across p = 1…P: the reaction's spread on each frame against its value
        # there (frames where it is at least reaction_floor × its peak)
        p_keys = [f"stress_p{p}" for p in range(1, self.P + 1)]
        r_all = np.stack([reaction_magnitude(runs[k], joint) for k in p_keys])
        r_spread = np.nanmax(r_all, axis=0) - np.nanmin(r_all, axis=0)
        r_local = np.nanmax(r_all, axis=0)
        r_peak = float(np.nanmax(r_local))
        counted = r_local >= threshold("reaction_floor") * r_peak
        local = np.where(counted, r_spread / np.where(counted, r_local, 1.0), np.nan)
        kr = int(np.nanargmax(local)) if np.isfinite(local).any() else 0
        r_local_rel = float(local[kr]) if np.isfinite(local).any() else float("nan")
        r_rel = float(np.nanmax(r_spread)) / r_peak
        frames[f"R_{joint}_spread_over_local"] = local
        f_spread = _spread([runs[k].force for k in p_keys])
        f_peak = np.nanmax(np.stack([runs[k].force for k in p_keys]), axis=(0, 1))
        f_rel_per = np.nanmax(f_spread, axis=0) / np.maximum(f_peak, 1e-12)
        iw = int(np.nanargmax(f_rel_per)) if np.isfinite(f_rel_per).any() else 0
        lo_p = p_keys[int(np.nanargmin(r_all[:, kr]))] if np.isfinite(local).any() else p_keys[0]
        hi_p = p_keys[int(np.nanargmax(r_all[:, kr]))] if np.isfinite(local).any() else p_keys[0]
        # other costs (23), (24) versus (22) p = 2; the power cost as written leaves forces
        # undetermined where the muscles do not move (Cost.undetermined)
        other = {
            k: float(np.nanmax(np.abs(runs[k].force - ref.force) / fmax))
            for k in ("force_p2", "power_p2", "power_p2_regularized")
        }
        undetermined = (
            Cost("power", 2.0)
            .undetermined(runs["power_p2"].problem, rtol=threshold("free_weight"))
            .any(axis=1)
        )
        frames["power_undetermined"] = undetermined
        d_raw = np.abs(runs["power_p2"].force - ref.force) / fmax
        determined_change = (
            float(np.nanmax(d_raw[~undetermined])) if (~undetermined).any() else float("nan")
        )
        d_reg = np.abs(runs["power_p2"].force - runs["power_p2_regularized"].force) / fmax
        # pseudoinverse (the paper's post-processing, and with release) versus the p = 2 QP
        equal_tol = threshold("equal")
        pinv = {}
        for key in ("pseudoinverse", "pseudoinverse_release"):
            if key not in runs:  # a physiological study (Study.run leaves eq. 25 out)
                pinv[key] = (0, float("nan"))
                continue
            sol = runs[key]
            per_frame = np.nanmax(np.abs(sol.force - ref.force) / fmax, axis=1)
            both = (sol.status == "optimal") & (ref.status == "optimal")
            frames[f"{key}_equals_qp"] = both & (per_frame < equal_tol)
            pinv[key] = (
                int(np.sum(both & (per_frame < equal_tol))),
                float(np.nanmax(np.abs(sol.force - ref.force))),
            )
        n_equal, pi_max = pinv["pseudoinverse"]
        n_equal_r, pi_max_r = pinv["pseudoinverse_release"]
        K = len(ref.time)
        metrics: dict[str, tuple[float, str]] = {
            "muscles above lower bound, p = 1": (
                float(len(recruited["stress_p1"])),
                f"({' '.join(recruited['stress_p1'])})",
            ),
            "muscles above lower bound, p = 2": (
                float(len(recruited.get("stress_p2", []))),
                f"({' '.join(recruited.get('stress_p2', []))})",
            ),
            "frames whose active set differs, p = 1 vs 2": (float(frames_diff_set), f"of {K}"),
            f"largest spread of |R_{joint}| over p = 1..{self.P} / its local value": (
                r_local_rel,
                f"(t = {ref.time[kr]:.3g} s)",
            ),
            f"spread of |R_{joint}| over p = 1..{self.P} / peak |R_{joint}|": (r_rel, ""),
            f"spread of F over p = 1..{self.P} / peak F, largest ({names[iw]})": (
                float(f_rel_per[iw]),
                "",
            ),
            "max |F_force - F_stress| / F_max (p = 2)": (other["force_p2"], ""),
            "max |F_power - F_stress| / F_max (p = 2, eq. 24 as written)": (
                other["power_p2"],
                "",
            ),
            f"max |F_power - F_stress| / F_max (p = 2, regularized eps = "
            f"{_short(self.power.regularization)})": (other["power_p2_regularized"], ""),
            "frames where the power cost leaves forces undetermined": (
                float(undetermined.sum()),
                f"of {K}",
            ),
            "max |F_power - F_power,regularized| / F_max": (float(np.nanmax(d_reg)), ""),
            f"frames pseudoinverse == QP ({_short(equal_tol)} F_max), paper's post-processing": (
                float(n_equal),
                f"of {K}",
            ),
            "frames pseudoinverse == QP, with release": (float(n_equal_r), f"of {K}"),
            "max |F_pinv - F_QP|, paper's post-processing": (pi_max, "N"),
            "max |F_pinv - F_QP|, with release": (pi_max_r, "N"),
        }
        values = {
            "only_in_p2": float(len(only2)),
            "recruitment_differs": float(
                set(recruited["stress_p1"]) != set(recruited.get("stress_p2", []))
            ),
            "frames_active_set_differs": float(frames_diff_set),
            "frames": float(K),
            "reaction_spread": r_rel,
            "reaction_spread_percent": 100 * r_rel,
            "reaction_local_spread": r_local_rel,
            "reaction_local_percent": 100 * r_local_rel,
            "reaction_frames": float(counted.sum()),
            "force_spread_percent": 100 * float(f_rel_per[iw]),
            "force_cost_percent": 100 * other["force_p2"],
            "power_cost_percent": 100 * other["power_p2_regularized"],
            "power_raw_percent": 100 * other["power_p2"],
            "power_determined_percent": 100 * determined_change,
            "power_undetermined": float(undetermined.sum()),
            "smaller_cost_change": min(other["force_p2"], other["power_p2_regularized"]),
            "larger_cost_change": max(other["force_p2"], other["power_p2_regularized"]),
            "pinv_equal": float(n_equal),
            "pinv_frames": float(K) if "pseudoinverse" in runs else 0.0,
            "pinv_release_equal": float(n_equal_r),
            "equal_threshold": equal_tol,
        }
        context = {
            "joint": joint,
            "P": self.P,
            "recruited_p1": ", ".join(recruited["stress_p1"]),
            "recruited_p2": ", ".join(recruited.get("stress_p2", [])),
            "reaction_local_text": (
                f"t = {ref.time[kr]:.3g} s: {fmt_num(float(np.nanmin(r_all[:, kr])), 'N')} at "
                f"{lo_p.replace('stress_', '')}, {fmt_num(float(np.nanmax(r_all[:, kr])), 'N')} "
                f"at {hi_p.replace('stress_', '')}"
            ),
            "widest_muscle": names[iw],
            "pinv_max_text": fmt_num(pi_max, "N"),
            "pinv_release_max_text": fmt_num(pi_max_r, "N"),
            "equal_text": _short(equal_tol),
            "epsilon_text": _short(self.power.regularization),
        }
        notes = [
            f"units: time s, F N, R_<joint> N (magnitude); active = sigma > sigma_min + "
            f"{threshold('active'):g} (sigma_max - sigma_min)"
        ]
        # the figure shows the muscles whose force changes most across the costs
        spread_all = np.nanmax(_spread([s.force for s in runs.values()]), axis=0) / fmax
        self._show = [names[i] for i in np.argsort(-spread_all)[: min(3, len(names))]]
        return Measurements(frames, summary, metrics, values, context, notes)

    def draw(self, m: Measurements, sols: dict[str, MotionSolution], out_dir: Path):
        names = list(next(iter(sols.values())).muscle_names)
        joint = self.joint
        fig, axes = figure_axes(len(self._show) + 1, height=2.4)
        styles = {
            "force_p2": "--", "power_p2": "-.", "power_p2_regularized": (0, (3, 1, 1, 1, 1, 1)),
            "pseudoinverse": ":", "pseudoinverse_release": (0, (1, 3)),
        }
        for ax, mu in zip(axes, self._show, strict=False):
            i = names.index(mu)
            for k, sol in sols.items():
                ax.plot(sol.time, sol.force[:, i], ls=styles.get(k, "-"), label=k)
            ax.set_ylabel(f"F of {mu} [N]")
            ax.set_title(f"muscle {mu}")
        axes[0].legend(ncol=3, fontsize=8)
        for k, sol in sols.items():
            axes[-1].plot(sol.time, reaction_magnitude(sol, joint), ls=styles.get(k, "-"), label=k)
        axes[-1].set_ylabel(f"|R_{joint}| [N]")
        axes[-1].set_title(f"reaction magnitude in joint {joint}")
        axes[-1].set_xlabel("time t [s]")
        axes[-1].legend(ncol=3, fontsize=8)
        synthetic = next(iter(sols.values())).synthetic
        return [
            save_figure(
                fig,
                out_dir / "fig13_costs.png",
                f"Fig. 13: cost functions (stress p = 1..{self.P}, force, power, pseudoinverse)",
                synthetic=synthetic,
            )
        ]


def costs_study(
    model: Model, traj: Trajectory, P: int = 3, joint: str | None = None,
    regularization: float = 1e-3,
) -> StudyResult:
    """Compare the cost functions (see :class:`CostsStudy`)."""
    return CostsStudy(P, joint, regularization).run(model, traj)
