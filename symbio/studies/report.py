"""The report: CSV per study, PNG figures and report.md with the paper's conclusions, each
beside its number, and the table of every threshold the verdicts use. The report folder is
written whole: built in a temporary sibling and renamed into place."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path

from symbio.atomic import replacing_dir
from symbio.model import load_model
from symbio.model.bundled import resolve_model_file
from symbio.motion import Trajectory, load_motion
from symbio.studies.base import StudyResult
from symbio.studies.coordinates import coordinates_study
from symbio.studies.costs import costs_study
from symbio.studies.criteria import THRESHOLDS, Conclusion
from symbio.studies.decomposition import decomposition_study
from symbio.studies.measures import SYNTHETIC_NOTE
from symbio.studies.motion import motion_figure
from symbio.studies.paths import paths_study
from symbio.studies.tables import fmt_num, md_cell

__all__ = ["ReportFolderError", "oi_variant_path", "reproduce", "write_report"]


class ReportFolderError(ValueError):
    """The output folder holds something other than a symbio report."""


def resolve_model_path(model_path: str | Path) -> Path:
    """``model_path`` as given if it exists, else the bundled model of that name."""
    return resolve_model_file(model_path)


def oi_variant_path(model_path: str | Path) -> Path:
    """The origin–insertion variant next to a model file: ``<stem>_oi.toml``."""
    p = Path(model_path)
    return p.with_name(f"{p.stem}_oi{p.suffix}")


#: the order of the paper's §7 conclusions, by the study that bears on each
FINAL_ORDER = ("paths", "decomposition", "costs", "coordinates")


def _final_conclusions(by_name: Mapping[str, StudyResult]) -> list[Conclusion]:
    """§7 of the paper, each beside the number of the study that bears on it."""
    order = [n for n in FINAL_ORDER if n in by_name] + [
        n for n in by_name if n not in FINAL_ORDER
    ]
    return [c for n in order for c in by_name[n].final]


def _thresholds_table() -> list[str]:
    lines = ["| threshold | value | meaning |", "|---|---|---|"]
    for name, t in THRESHOLDS.items():
        lines.append(f"| {name} | {t.value:g} {md_cell(t.unit)} | {md_cell(t.meaning)} |")
    return lines


def _check_replaceable(out: Path) -> None:
    if out.exists() and (
        not out.is_dir() or (any(out.iterdir()) and not (out / "report.md").is_file())
    ):
        raise ReportFolderError(
            f"{out} exists and is not a symbio report folder (no report.md); it is not "
            "replaced: choose another output folder"
        )


def write_report(
    results: Iterable[StudyResult] | Mapping[str, StudyResult],
    out_dir: str | Path = "report",
    traj: Trajectory | None = None,
    notes: Iterable[str] = (),
) -> Path:
    """Write one CSV (and a summary CSV) per study, its PNG figure(s), the motion figure
    (Fig. 9, when ``traj`` is given) and ``report.md`` into ``out_dir`` (replaced whole);
    return the path of report.md."""
    out = Path(out_dir)
    _check_replaceable(out)
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    by_name = {r.name: r for r in items}
    final = _final_conclusions(by_name)
    synthetic = any(r.synthetic for r in items) or bool(traj is not None and traj.synthetic)
    with replacing_dir(out) as tmp:
        lines = ["# Sensitivity studies: the four comparisons of seed 004 (§6, Figs. 9–13)", ""]
        if synthetic:
            lines += [
                f"> **{SYNTHETIC_NOTE}.** Numbers here are from that task, not the paper's.",
                "",
            ]
        lines += [f"> {md_cell(n)}" for n in notes]
        if notes:
            lines.append("")
        lines += [
            "Each conclusion of the paper is stated beside the number that supports or "
            "contradicts it; the verdict is computed from the numbers by the criterion in the "
            "last column, with the thresholds below. Where the task cannot test a claim the "
            "verdict is 'not tested on this task', with the reason.",
            "",
            *_thresholds_table(),
            "",
            "## Conclusions",
            "",
            "| section | the paper's conclusion | number | verdict | criterion |",
            "|---|---|---|---|---|",
        ]
        for c in [c for r in items for c in r.conclusions] + final:
            lines.append(c.line()[:-1] + f" {md_cell(c.criterion)} |")
        lines.append("")
        if traj is not None:
            fig9 = motion_figure(traj, tmp / "fig9_motion.png")
            lines += ["## Motion (Fig. 9)", "", f"![Fig. 9]({fig9.name})", ""]
        for r in items:
            csvs = r.write_csv(tmp)
            figs = r.draw(tmp)
            lines += [f"## {r.name}: {md_cell(r.title)}", "", "| quantity | value |", "|---|---|"]
            for k, (v, unit) in r.metrics.items():
                lines.append(f"| {md_cell(k)} | {md_cell(fmt_num(v, unit))} |")
            lines.append("")
            lines.append("Tables: " + ", ".join(f"[{p.name}]({p.name})" for p in csvs))
            lines.append("")
            lines += [f"![{p.stem}]({p.name})" for p in figs]
            lines.append("")
        (tmp / "report.md").write_text("\n".join(lines), encoding="utf-8")
    return out / "report.md"


def reproduce(
    out_dir: str | Path = "report",
    model_path: str | Path = "upper_limb",
    oi_path: str | Path | None = None,
) -> dict[str, StudyResult]:
    """Run the four studies on the synthetic task and write the report into ``out_dir``.
    The paths study needs an origin–insertion variant (``oi_path``, default
    ``<stem>_oi.toml`` beside the model); without one it is left out and the report says so."""
    model_path = resolve_model_path(model_path)
    model = load_model(model_path)
    oi_file = Path(oi_path) if oi_path else oi_variant_path(model_path)
    traj = load_motion(model, "synthetic")
    results: dict[str, StudyResult] = {"coordinates": coordinates_study(model, traj)}
    notes = []
    if oi_file.exists():
        results["paths"] = paths_study(model, load_model(oi_file), traj)
    else:
        notes.append(
            f"The paths study (§6.2) is left out: no origin-insertion variant {oi_file.name} "
            "beside the model (give one with --oi FILE)."
        )
    results["decomposition"] = decomposition_study(model, traj)
    results["costs"] = costs_study(model, traj)
    write_report(results, out_dir, traj=traj, notes=notes)
    return results
