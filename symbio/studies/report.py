"""The report: CSV per study, PNG figures and report.md with the paper's conclusions, each
beside its number, and the table of every threshold the verdicts use — for one motion, or
for every synthetic task of the model (each claim on every task). The report folder is
written whole: built in a temporary sibling and renamed into place."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from symbio.atomic import replacing_dir
from symbio.model import Model, load_model
from symbio.model.bundled import resolve_model_file
from symbio.model.names import identifier
from symbio.motion import MarkerData, Trajectory, load_motion, read_markers, synthetic_task
from symbio.motion.io import MARKER_SUFFIXES, csv_holds_markers
from symbio.motion.pipeline import trajectory_from_data
from symbio.motion.synthetic import resolve_task
from symbio.studies.base import StudyResult
from symbio.studies.coordinates import CoordinatesStudy
from symbio.studies.costs import CostsStudy
from symbio.studies.criteria import THRESHOLDS, Conclusion
from symbio.studies.decomposition import DecompositionStudy
from symbio.studies.measures import SYNTHETIC_NOTE
from symbio.studies.motion import motion_figure
from symbio.studies.paths import PathsStudy
from symbio.studies.tables import fmt_num, md_cell

__all__ = [
    "ReportFolderError",
    "TaskReport",
    "VerdictChanges",
    "oi_variant_path",
    "reproduce",
    "run_studies",
    "verdict_changes",
    "write_report",
]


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


@dataclass
class TaskReport:
    """The studies of one motion: a synthetic task of the model file or the user's motion
    (``name``, ``description``), its trajectory and the results by study name."""

    name: str
    results: dict[str, StudyResult]
    traj: Trajectory | None = None
    description: str = ""


def _as_tasks(results, traj: Trajectory | None) -> list[TaskReport]:
    if isinstance(results, TaskReport):
        return [results]
    items = list(results.values()) if isinstance(results, Mapping) else list(results)
    if items and all(isinstance(r, TaskReport) for r in items):
        return items
    return [TaskReport("task", {r.name: r for r in items}, traj)]


@dataclass
class VerdictChanges:
    """The paper's conclusions judged twice on one motion — with ideal muscles and with
    another muscle model — and those whose verdict differs. The criterion: among the claims
    judged both times (neither verdict "not tested…"), the verdicts — supported,
    contradicted, partly supported…, without the reason after a colon — differ; claims
    judged only once are listed apart (``untested``). The numbers are in the evidence."""

    muscles: str
    judged: int
    changed: list[tuple[str, str, str]]  # (section and claim, ideal verdict, other verdict)
    untested: list[str] = field(default_factory=list)  # claims not judged both times

    def summary(self) -> str:
        """One line for the report and the console."""
        head = (f"verdicts with {self.muscles} muscles against ideal ones: "
                f"{len(self.changed)} of {self.judged} conclusions judged both times change")
        if self.changed:
            head += ": " + "; ".join(f"{claim} ({a} -> {b})" for claim, a, b in self.changed)
        if self.untested:
            head += (f"; {len(self.untested)} not judged both times (not tested on this "
                     "task, or not defined for these muscles)")
        return head


def verdict_changes(ideal: Iterable[StudyResult], other: Iterable[StudyResult],
                    muscles: str | None = None) -> VerdictChanges:
    """Pair the conclusions of the same studies run with ideal muscles and with another
    muscle model (by section and claim) and list those whose verdict changed."""

    def table(results: Iterable[StudyResult]) -> dict[tuple[str, str], Conclusion]:
        items = list(results)
        cs = [c for r in items for c in r.conclusions] + _final_conclusions(
            {r.name: r for r in items})
        return {(c.section, c.key or c.claim): c for c in cs}

    other = list(other)
    a, b = table(ideal), table(other)
    if muscles is None:
        notes = [n for r in other for n in r.notes if n.startswith("muscles: ")]
        muscles = notes[0].split()[1] if notes else "other"
    head = {k: (a[k].verdict.split(":")[0], b[k].verdict.split(":")[0]) for k in a if k in b}
    both = [k for k, (x, y) in head.items()
            if not (x.startswith("not tested") or y.startswith("not tested"))]
    changed = [(f"{k[0]} {a[k].claim}", *head[k]) for k in both if head[k][0] != head[k][1]]
    untested = [f"{k[0]} {a[k].claim}" for k in head if k not in both]
    return VerdictChanges(muscles, len(both), changed, untested)


def _verdict_cell(c: Conclusion) -> str:
    return f"**{md_cell(c.verdict)}**: {md_cell(c.evidence)}"


def _conclusion_rows(tasks: list[TaskReport]) -> list[str]:
    """One row per claim: its verdict and number on every task (claims in study order)."""
    per_task = []
    for t in tasks:
        items = list(t.results.values())
        cs = [c for r in items for c in r.conclusions] + _final_conclusions(t.results)
        per_task.append({(c.section, c.key or c.claim): c for c in cs})
    order: list[tuple[str, str]] = []
    for table in per_task:
        order += [k for k in table if k not in order]
    if len(tasks) == 1:
        head = ["| section | the paper's conclusion | number | verdict | criterion |",
                "|---|---|---|---|---|"]
        rows = []
        for k in order:
            c = per_task[0][k]
            rows.append(c.line()[:-1] + f" {md_cell(c.criterion)} |")
        return head + rows
    head = [
        "| section | the paper's conclusion | "
        + " | ".join(f"task {md_cell(t.name)}" for t in tasks)
        + " | criterion |",
        "|---|---|" + "---|" * len(tasks) + "---|",
    ]
    rows = []
    for k in order:
        first = next(table[k] for table in per_task if k in table)
        cells = [_verdict_cell(table[k]) if k in table else "—" for table in per_task]
        rows.append(
            f"| {md_cell(first.section)} | {md_cell(first.claim)} | "
            + " | ".join(cells)
            + f" | {md_cell(first.criterion)} |"
        )
    return head + rows


def _study_sections(t: TaskReport, folder: Path, prefix: str, level: str) -> list[str]:
    """The motion figure and, per study, its key numbers, tables and figures (written into
    ``folder``, linked as ``prefix``/file)."""
    lines: list[str] = []
    if t.traj is not None:
        fig9 = motion_figure(t.traj, folder / "fig9_motion.png")
        lines += [f"{level} Motion (Fig. 9)", "", f"![Fig. 9]({prefix}{fig9.name})", ""]
    for r in t.results.values():
        csvs = r.write_csv(folder)
        figs = r.draw(folder)
        lines += [f"{level} {r.name}: {md_cell(r.title)}", "", "| quantity | value |", "|---|---|"]
        for k, (v, unit) in r.metrics.items():
            lines.append(f"| {md_cell(k)} | {md_cell(fmt_num(v, unit))} |")
        lines.append("")
        lines.append("Tables: " + ", ".join(f"[{p.name}]({prefix}{p.name})" for p in csvs))
        lines.append("")
        lines += [f"![{p.stem}]({prefix}{p.name})" for p in figs]
        lines.append("")
    return lines


def write_report(
    results: Iterable[StudyResult] | Mapping[str, StudyResult] | Iterable[TaskReport],
    out_dir: str | Path = "report",
    traj: Trajectory | None = None,
    notes: Iterable[str] = (),
) -> Path:
    """Write one CSV (and a summary CSV) per study, its PNG figure(s), the motion figure
    (Fig. 9, when the trajectory is given) and ``report.md`` into ``out_dir`` (replaced
    whole); return the path of report.md. ``results`` are the studies of one motion, or
    several :class:`TaskReport` (each task's files then go into a folder of its name, and
    the conclusions table shows every claim on every task)."""
    out = Path(out_dir)
    _check_replaceable(out)
    tasks = _as_tasks(results, traj)
    notes = list(notes)
    synthetic = any(
        r.synthetic for t in tasks for r in t.results.values()
    ) or any(t.traj is not None and t.traj.synthetic for t in tasks)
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
        ]
        if len(tasks) > 1:
            lines += ["## Tasks", "", "| task | frames | what it is |", "|---|---|---|"]
            for t in tasks:
                n = len(t.traj) if t.traj is not None else 0
                lines.append(f"| {md_cell(t.name)} | {n} | {md_cell(t.description)} |")
            lines.append("")
        lines += ["## Conclusions", "", *_conclusion_rows(tasks), ""]
        if len(tasks) == 1:
            lines += _study_sections(tasks[0], tmp, "", "##")
        else:
            for t in tasks:
                folder = tmp / t.name
                folder.mkdir()
                lines += [f"## Task {md_cell(t.name)}", ""]
                if t.description:
                    lines += [md_cell(t.description), ""]
                lines += _study_sections(t, folder, f"{t.name}/", "###")
        (tmp / "report.md").write_text("\n".join(lines), encoding="utf-8")
    return out / "report.md"


def run_studies(
    model: Model,
    traj: Trajectory,
    oi_model: Model | None = None,
    markers: MarkerData | None = None,
    kernels_dir: str | Path | None = None,
) -> dict[str, StudyResult]:
    """The four comparisons on one motion (the paths study only with ``oi_model``);
    ``markers``: the motion's raw markers, for the coordinates study's two-code comparison."""
    results = {"coordinates": CoordinatesStudy(markers=markers).run(model, traj, kernels_dir)}
    if oi_model is not None:
        results["paths"] = PathsStudy(oi_model).run(model, traj, kernels_dir)
    results["decomposition"] = DecompositionStudy().run(model, traj, kernels_dir)
    results["costs"] = CostsStudy().run(model, traj, kernels_dir)
    return results


def reproduce(
    out_dir: str | Path = "report",
    model_path: str | Path = "upper_limb",
    oi_path: str | Path | None = None,
    *,
    tasks: Sequence[str] | None = None,
    motion: str | Path | None = None,
    progress: Callable[[str], None] | None = None,
    **motion_options,
) -> dict[str, dict[str, StudyResult]]:
    """Run the four studies on every synthetic task of the model (``tasks``: some of them,
    by name) — or, with ``motion`` (a marker or angle file, read with ``motion_options``),
    on that motion (and on ``tasks`` only if given too) — and write the report into
    ``out_dir``. The paths study needs an origin–insertion variant (``oi_path``, default
    ``<stem>_oi.toml`` beside the model); without one it is left out and the report says
    so. Returns the results by task (or motion file stem) and study."""
    model_path = resolve_model_path(model_path)
    model = load_model(model_path)
    oi_file = Path(oi_path) if oi_path else oi_variant_path(model_path)
    oi_model = load_model(oi_file) if oi_file.exists() else None
    notes = []
    if oi_model is None:
        notes.append(
            f"The paths study (§6.2) is left out: no origin-insertion variant {oi_file.name} "
            "beside the model (give one with --oi FILE)."
        )
    chosen: list[str | None]
    if tasks is not None:
        chosen = list(tasks)
    elif motion is not None:
        chosen = []
    else:
        chosen = [t.name for t in model.tasks] or [None]
    reports = []
    for name in chosen:
        task = resolve_task(model, name)
        markers = synthetic_task(model, task=task)
        traj = trajectory_from_data(model, markers)
        label = task.name if task is not None else "synthetic"
        if progress:
            progress(f"task {label}: {len(traj)} frames")
        results = run_studies(model, traj, oi_model, markers)
        reports.append(TaskReport(label, results, traj, task.description if task else ""))
    if motion is not None:
        traj = load_motion(model, motion, **motion_options)
        markers = None
        if Path(motion).suffix.lower() in MARKER_SUFFIXES and (
            Path(motion).suffix.lower() != ".csv"
            or csv_holds_markers(motion, model, motion_options.get("names") or ())
        ):
            markers = read_markers(
                motion, units=motion_options.get("units"),
                axes=motion_options.get("axes", ("X", "Y")),
            )
        label = identifier(Path(motion).stem)
        if progress:
            progress(f"motion {Path(motion).name}: {len(traj)} frames")
        results = run_studies(model, traj, oi_model, markers)
        reports.append(TaskReport(label, results, traj, f"the motion of {Path(motion).name}"))
    write_report(reports, out_dir, notes=notes)
    return {r.name: r.results for r in reports}
