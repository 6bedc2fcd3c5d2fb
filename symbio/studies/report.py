"""The report: CSV per study, PNG figures and report.md with the paper's conclusions."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from symbio.model import load_model
from symbio.model.bundled import resolve_model_file
from symbio.motion import Trajectory, load_motion
from symbio.studies._common import (
    SYNTHETIC_NOTE,
    Conclusion,
    StudyResult,
    fmt_num,
    md_cell,
)
from symbio.studies.coordinates import coordinates_study
from symbio.studies.costs import costs_study
from symbio.studies.decomposition import decomposition_study
from symbio.studies.motion import motion_figure
from symbio.studies.paths import paths_study

#: A relative change above this counts as "very sensitive" in the §7 summary.
SENSITIVE_FRACTION = 0.05


def resolve_model_path(model_path: str | Path) -> Path:
    """``model_path`` as given if it exists, else the bundled model of that name."""
    return resolve_model_file(model_path)


def oi_variant_path(model_path: str | Path) -> Path:
    """The origin–insertion variant next to a model file: ``<stem>_oi.toml``."""
    p = Path(model_path)
    return p.with_name(f"{p.stem}_oi{p.suffix}")


def _final_conclusions(by_name: Mapping[str, StudyResult]) -> list[Conclusion]:
    """§7 of the paper, each beside the number of the study that bears on it."""
    out: list[Conclusion] = []
    if "paths" in by_name:
        c = by_name["paths"].conclusions[0]
        out.append(
            Conclusion(
                "§7",
                "Force sharing is very sensitive to the path model near the joints (effective "
                "paths, non-vanishing moment arms)",
                c.evidence,
                c.verdict,
            )
        )
    if "decomposition" in by_name:
        r = by_name["decomposition"]
        rel = r.metrics["largest shortfall relative to the original's force"][0]
        top = r.summary["muscle"][0] if r.summary["muscle"] else "-"
        top_rel = r.summary["max_abs_change_over_F_max"][0] if r.summary["muscle"] else 0.0
        out.append(
            Conclusion(
                "§7",
                "Results are very sensitive to the number of muscles (decomposing a muscle)",
                f"split muscle loses up to {100 * rel:.1f} % of its force; {top} changes by up "
                f"to {100 * top_rel:.1f} % of its F_max",
                "supported" if max(rel, top_rel) > SENSITIVE_FRACTION else "contradicted",
            )
        )
    if "costs" in by_name:
        c = by_name["costs"].conclusions[2]
        p1 = by_name["costs"].conclusions[0]
        out.append(
            Conclusion(
                "§7",
                "The choice of the cost function is of great importance",
                f"{c.evidence}; recruitment p = 1 vs p = 2: {p1.verdict}",
                c.verdict,
            )
        )
    if "coordinates" in by_name:
        c = by_name["coordinates"].conclusions[0]
        out.append(
            Conclusion(
                "§7",
                "Optimization solutions do not depend on the choice of coordinate system (for "
                "this simple model)",
                c.evidence,
                c.verdict,
            )
        )
    return out


def write_report(
    results: Iterable[StudyResult] | Mapping[str, StudyResult],
    out_dir: str | Path = "report",
    traj: Trajectory | None = None,
) -> Path:
    """Write one CSV (and a summary CSV) per study, its PNG figure(s), the motion figure
    (Fig. 9, when ``traj`` is given) and ``report.md``; return the path of report.md."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    by_name = {r.name: r for r in items}
    synthetic = any(r.synthetic for r in items) or bool(traj is not None and traj.synthetic)
    lines = ["# Sensitivity studies: the four comparisons of seed 004 (§6, Figs. 9–13)", ""]
    if synthetic:
        lines += [f"> **{SYNTHETIC_NOTE}.** Numbers here are from that task, not the paper's.", ""]
    lines += [
        "Each conclusion of the paper is stated beside the number that supports or contradicts "
        "it. Thresholds: 'equal' means within 1e-6 × F_max; 'very/considerably sensitive' means a "
        "change above 5 % of F_max; the elbow reaction 'does not change considerably' if its "
        "relative spread is below half that of the most affected muscle.",
        "",
        "## Conclusions",
        "",
        "| section | the paper's conclusion | number | verdict |",
        "|---|---|---|---|",
    ]
    for r in items:
        lines += [c.line() for c in r.conclusions]
    lines += [c.line() for c in _final_conclusions(by_name)]
    lines.append("")
    if traj is not None:
        fig9 = motion_figure(traj, out / "fig9_motion.png")
        lines += ["## Motion (Fig. 9)", "", f"![Fig. 9]({fig9.name})", ""]
    for r in items:
        csvs = r.write_csv(out)
        figs = r.draw(out)
        lines += [f"## {r.name}: {r.title}", "", "| quantity | value |", "|---|---|"]
        for k, (v, unit) in r.metrics.items():
            lines.append(f"| {md_cell(k)} | {md_cell(fmt_num(v, unit))} |")
        lines.append("")
        lines.append("Tables: " + ", ".join(f"[{p.name}]({p.name})" for p in csvs))
        lines.append("")
        lines += [f"![{p.stem}]({p.name})" for p in figs]
        lines.append("")
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


def reproduce(
    out_dir: str | Path = "report",
    model_path: str | Path = "upper_limb",
    oi_path: str | Path | None = None,
) -> dict[str, StudyResult]:
    """Run the four studies on the synthetic task and write the report into ``out_dir``."""
    model_path = resolve_model_path(model_path)
    model = load_model(model_path)
    oi = load_model(oi_path or oi_variant_path(model_path))
    traj = load_motion(model, "synthetic")
    results = {
        "coordinates": coordinates_study(model, traj),
        "paths": paths_study(model, oi, traj),
        "decomposition": decomposition_study(model, traj),
        "costs": costs_study(model, traj),
    }
    write_report(results, out_dir, traj=traj)
    return results
