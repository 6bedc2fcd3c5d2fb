"""§6.3, Fig. 12: one muscle decomposed into k identical sub-muscles (the variant: a
:class:`~symbio.model.processor.SplitMuscle` operation on the model)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.model.processor import ModelProcessor, SplitMuscle
from symbio.motion import Trajectory
from symbio.optimize import Cost
from symbio.optimize.problem import reference_lengths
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
    threshold,
)
from symbio.studies.figures import figure_axes, save_figure
from symbio.studies.measures import active_mask, f_max, infeasible, moment_arms, similar_role
from symbio.studies.tables import fmt_num


def default_muscle(model: Model) -> str:
    """The muscle the paper would split: the one crossing the most joints, the largest
    PCSA among those (m4, the biceps, for the upper limb)."""
    return max(model.muscles, key=lambda m: (len(model.crossed_joints(m)), m.pcsa)).name


class DecompositionStudy(Study):
    """Split ``muscle`` into ``into`` sub-muscles, solve the stress cost of power ``p`` with
    both models, compare the sum of the sub-muscle forces with the original's force frame
    by frame, and rank the other muscles by how much force they take up."""

    name = "decomposition"
    criteria = (
        Criterion(
            "§6.3",
            "With p = {p:g} the sum of the sub-muscle forces of {muscle} is smaller than the "
            "force of {muscle} in the original model",
            "{below:.0f} of {active:.0f} active frames; largest shortfall {shortfall_text} "
            "({shortfall_percent:.1f} % of the original's force), PCSA sharing '{sharing}'",
            AllOf("below", "active"),
            Premise(NonZero("active"), "{muscle} is not active (above σ_min) on any frame"),
            key="smaller_sum",
        ),
        Criterion(
            "§6.3",
            "The reduced effort is compensated by increased effort of the muscles with a similar "
            "role",
            "muscles with a role similar to {muscle}'s (crossing only joints it crosses, with "
            "its action there): {similar_text}; they take {similar_percent:.0f} % of the other "
            "muscles' force increase ({takers_text})",
            And((NonZero("similar_takers"), Above("similar_share_of_increase", "similar_share"))),
            Premise(
                And((NonZero("below"), NonZero("similar_muscles"))),
                "the split leaves no effort to compensate ({below:.0f} frames with a smaller "
                "sum, PCSA sharing '{sharing}') or no muscle has a role similar to {muscle}'s "
                "({similar_muscles:.0f})",
            ),
            key="similar_role",
        ),
        Criterion(
            "H&K 2012",
            "With the volume-weighted stress cost (Holmberg & Klarbring 2012) the sum of the "
            "sub-muscle forces equals the original muscle's force",
            "largest |{muscle} − sum| = {volume_shortfall_text} ({volume_shortfall_rel:.2g} of "
            "the original's peak force) over {volume_frames:.0f} frames",
            Below("volume_shortfall_rel", "equal"),
            Premise(
                And((NonZero("volume_frames"), NonZero("pcsa_conserved"))),
                "{volume_reason}",
            ),
            key="volume",
        ),
    )

    final = (
        Criterion(
            "§7",
            "Results are very sensitive to the number of muscles (decomposing a muscle)",
            "split muscle loses up to {shortfall_percent:.1f} % of its force; {top_muscle} "
            "changes by up to {top_change_percent:.1f} % of its F_max",
            Above("largest_change", "sensitive"),
            Premise(NonZero("active"), "{muscle} is not active (above σ_min) on any frame"),
        ),
    )

    def __init__(
        self, muscle: str | None = None, into: int = 2, pcsa="divide", p: float = 2.0
    ) -> None:
        self.muscle, self.into, self.pcsa, self.p = muscle, into, pcsa, p

    def _split(self, model: Model) -> SplitMuscle:
        muscle = self.muscle or default_muscle(model)
        pcsa = tuple(self.pcsa) if isinstance(self.pcsa, list) else self.pcsa
        return SplitMuscle(muscle, self.into, pcsa)

    @property
    def title(self) -> str:
        return (
            f"{self.muscle} split into {self.into} sub-muscles, PCSA '{self.pcsa}', stress cost "
            f"p = {self.p:g} (seed 004 §6.3, Fig. 12)"
        )

    def variants(self, model: Model) -> dict[str, ModelProcessor]:
        split = self._split(model)
        self.muscle = split.muscle
        return {"model": ModelProcessor(), "split": ModelProcessor((split,))}

    def runs(self, model: Model) -> list[Run]:
        runs = [Run("original", p=self.p), Run("split", variant="split", p=self.p)]
        if reference_lengths(model) is not None:  # the volume cost needs the muscles' lengths
            volume = Cost("volume", self.p)
            runs += [
                Run("original_volume", cost=volume),
                Run("split_volume", variant="split", cost=volume),
            ]
        return runs

    def measure(self, models, sols, traj: Trajectory) -> Measurements:
        model = models["model"]
        muscle = self.muscle
        s0, s1 = sols["original"], sols["split"]
        names0, names1 = list(s0.muscle_names), list(s1.muscle_names)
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
        fmax = dict(zip(names0, f_max(model, s0), strict=True))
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
        takers = [n for n in rank if np.nanmax(dF[n]) > threshold("equal") * fmax[n]]
        sub_pcsa = sum(models["split"].muscle(n).pcsa for n in subs)
        pcsa_conserved = bool(np.isclose(sub_pcsa, model.muscle(muscle).pcsa, rtol=1e-12))
        sharing = (
            self.pcsa
            if isinstance(self.pcsa, str)
            else "fractions " + ", ".join(map(str, self.pcsa))
        )
        # similar role: crossing only joints the split muscle crosses, with its action there
        similar = similar_role(model, muscle, moment_arms(model, traj))
        rise = {n: np.where(active, np.maximum(dF[n], 0.0), 0.0) for n in others}
        total_rise = float(sum(np.nansum(r) for r in rise.values()))
        similar_rise = float(sum(np.nansum(rise[n]) for n in similar))
        share = similar_rise / total_rise if total_rise > 0 else float("nan")
        similar_takers = [n for n in similar if n in takers]
        # the volume-weighted cost (decomposition-invariant)
        if "original_volume" in sols:
            v0, v1 = sols["original_volume"], sols["split_volume"]
            ok = (v0.status == "optimal") & (v1.status == "optimal")
            v_sum = np.sum(v1.force[:, [names1.index(n) for n in subs]], axis=1)
            v_orig = v0.force[:, i0]
            frames[f"F_{muscle}_original_volume_cost"] = v_orig
            frames[f"F_{muscle}_sum_of_subs_volume_cost"] = v_sum
            v_short = float(np.max(np.abs(v_orig - v_sum)[ok])) if ok.any() else float("nan")
            v_peak = float(np.nanmax(v_orig)) if ok.any() else float("nan")
            volume_frames, volume_reason = float(ok.sum()), "no frame solved with both models"
            if not pcsa_conserved:
                volume_reason = (
                    f"PCSA sharing '{sharing}' does not decompose {muscle}: the sub-muscles' "
                    "PCSA do not add up to the original's"
                )
        else:
            v_short = v_peak = float("nan")
            volume_frames = 0.0
            volume_reason = "a muscle path has no positive length at the reference posture"
        metrics: dict[str, tuple[float, str]] = {
            f"frames with {muscle} active (sigma > sigma_min)": (
                float(n_act),
                f"of {len(s0.time)}",
            ),
            f"active frames with sum of sub-muscles < {muscle}": (float(below), f"of {n_act}"),
            f"largest shortfall {muscle} - sum": (max_short, "N"),
            "largest shortfall relative to the original's force": (rel_short, ""),
            "infeasible frames, original / split": (float(infeasible(s0)), f"/ {infeasible(s1)}"),
        }
        for n in takers[:3]:
            metrics[f"largest increase of {n}"] = (float(np.nanmax(dF[n])), "N")
        metrics[f"share of the force increase taken by {', '.join(similar) or '-'}"] = (share, "")
        if "original_volume" in sols:
            metrics[f"volume cost: largest |{muscle} - sum of sub-muscles|"] = (v_short, "N")
        values = {
            "active": float(n_act),
            "below": float(below),
            "shortfall_relative": rel_short,
            "shortfall_percent": 100 * rel_short,
            "takers": float(len(takers)),
            "top_change_over_F_max": summary["max_abs_change_over_F_max"][0] if rank else 0.0,
            "top_change_percent": 100 * (summary["max_abs_change_over_F_max"][0] if rank else 0.0),
            "largest_change": max(
                rel_short, summary["max_abs_change_over_F_max"][0] if rank else 0.0
            ),
            "p": self.p,
            "similar_muscles": float(len(similar)),
            "similar_takers": float(len(similar_takers)),
            "similar_share_of_increase": share,
            "similar_percent": 100 * share,
            "volume_frames": volume_frames,
            "pcsa_conserved": float(pcsa_conserved),
            "volume_shortfall_rel": v_short / v_peak if v_peak > 0 else float("nan"),
        }
        context = {
            "muscle": muscle,
            "sharing": sharing,
            "shortfall_text": fmt_num(max_short, "N"),
            "takers_text": ", ".join(
                f"{n} +{fmt_num(float(np.nanmax(dF[n])), 'N')}" for n in takers[:4]
            )
            or "none",
            "top_muscle": rank[0] if rank else "-",
            "similar_text": ", ".join(similar) or "none",
            "volume_shortfall_text": fmt_num(v_short, "N"),
            "volume_reason": volume_reason,
        }
        notes = ["units: time s, F N; summary ranks the other muscles by max |change|"]
        self._plot = (f_orig, f_sum, subs, rank, dF, names0, names1, sharing)
        return Measurements(frames, summary, metrics, values, context, notes)

    def draw(self, m: Measurements, sols: dict[str, MotionSolution], out_dir: Path):
        s0, s1 = sols["original"], sols["split"]
        f_orig, f_sum, subs, rank, dF, names0, names1, sharing = self._plot
        muscle = self.muscle
        fig, axes = figure_axes(2, height=3.0)
        axes[0].plot(s0.time, f_orig, lw=2, label=f"{muscle}, {len(names0)}-muscle model")
        axes[0].plot(s1.time, f_sum, lw=2, ls="--", label=f"sum of {', '.join(subs)}")
        # identical sub-muscles carry equal forces: distinct dashes and markers keep each
        # visible on top of the others
        styles = [(0, (1, 1.5)), (0, (4, 3)), (0, (6, 2, 1, 2)), (0, (2, 4))]
        marks = ["o", "s", "^", "v", "D"]
        step = max(1, len(s1.time) // 12)
        for i, n in enumerate(subs):
            axes[0].plot(s1.time, s1.force[:, names1.index(n)], lw=1.2,
                         ls=styles[i % len(styles)], marker=marks[i % len(marks)], ms=4,
                         markevery=(i * step // max(len(subs), 1), step), label=n)
        axes[0].set_ylabel("muscle force F [N]")
        axes[0].set_title(
            f"{muscle} split into {self.into} sub-muscles (PCSA '{sharing}'), p = {self.p:g}"
        )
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
                f"Fig. 12: decomposition of {muscle} into {self.into} identical sub-muscles",
                synthetic=s0.synthetic,
            )
        ]


def decomposition_study(
    model: Model,
    traj: Trajectory,
    muscle: str | None = None,
    into: int = 2,
    pcsa="divide",
    p: float = 2.0,
) -> StudyResult:
    """Split ``muscle`` (default: :func:`default_muscle`) into ``into`` sub-muscles and
    compare (see :class:`DecompositionStudy`)."""
    return DecompositionStudy(muscle, into, pcsa, p).run(model, traj)
