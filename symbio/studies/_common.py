"""Shared pieces of the sensitivity studies: result objects, CSV writing, plotting helpers."""

from __future__ import annotations

import csv
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from symbio.model import Model
from symbio.solve import MotionSolution

SYNTHETIC_NOTE = (
    "SYNTHETIC motion: a flexion-extension task standing in for the recorded motion of "
    "seed 004, which is not available"
)

#: Relative tolerance below which two force histories are called "equal".
EQUAL_RTOL = 1e-6


@dataclass
class Conclusion:
    """One of the paper's conclusions beside the number that supports or contradicts it."""

    section: str  # e.g. "§6.1"
    claim: str  # the paper's statement
    evidence: str  # the number(s), with units
    verdict: str  # "supported" | "contradicted" | "partly supported" | "not reproduced"

    def line(self) -> str:
        """The conclusion as one Markdown table row."""
        cells = [self.section, self.claim, self.evidence, f"**{self.verdict}**"]
        return "| " + " | ".join(md_cell(c) for c in cells) + " |"


@dataclass
class StudyResult:
    """Tables, key numbers, conclusions and figures of one study.

    - ``frames``: per-frame table (column name → (K,) array), written as ``<name>.csv``;
    - ``summary``: per-item table (column → list), written as ``<name>_summary.csv``;
    - ``metrics``: the key numbers (name → (value, unit)) reported in report.md;
    - ``conclusions``: the paper's claims with the supporting/contradicting number;
    - ``draw``: draws the figure(s) into a directory and returns their paths.
    """

    name: str
    title: str
    frames: dict[str, np.ndarray]
    summary: dict[str, list[Any]]
    metrics: dict[str, tuple[float, str]]
    conclusions: list[Conclusion]
    synthetic: bool
    draw: Callable[[Path], list[Path]] = field(repr=False)
    notes: list[str] = field(default_factory=list)

    def write_csv(self, out_dir: str | Path) -> list[Path]:
        """Write the per-frame table and the summary table as CSV; return the paths."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        header = [f"study {self.name}: {self.title}"]
        if self.synthetic:
            header.append(SYNTHETIC_NOTE)
        header += self.notes
        paths = [out / f"{self.name}.csv"]
        write_table(paths[0], self.frames, header)
        if self.summary:
            paths.append(out / f"{self.name}_summary.csv")
            write_table(paths[1], self.summary, header)
        return paths


def md_cell(text: str) -> str:
    """Escape the characters that would break a Markdown table cell."""
    return str(text).replace("|", "\\|").replace("\n", " ")


def write_table(path: Path, columns: dict[str, Sequence[Any]], header: Sequence[str]) -> None:
    """Write columns of equal length as CSV with '#' comment lines first."""
    names = list(columns)
    n = len(next(iter(columns.values()))) if columns else 0
    with open(path, "w", newline="", encoding="utf-8") as fh:
        for line in header:
            fh.write(f"# {line}\n")
        w = csv.writer(fh)
        w.writerow(names)
        for k in range(n):
            w.writerow([_fmt(columns[c][k]) for c in names])


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, np.integer):
        return str(int(v))
    return str(v)


def f_max(model: Model) -> np.ndarray:
    """Maximal isometric force σ_max·A of each muscle [N]."""
    return np.array([m.pcsa * m.stress_max for m in model.muscles])


def active_mask(model: Model, sol: MotionSolution, margin: float = 1e-3) -> np.ndarray:
    """(K, m) True where a muscle's stress is above σ_min by more than ``margin``·(σ_max−σ_min)."""
    smin = np.array([m.stress_min for m in model.muscles])
    smax = np.array([m.stress_max for m in model.muscles])
    return np.nan_to_num(sol.sigma, nan=-np.inf) > smin + margin * (smax - smin)


def reaction_magnitude(sol: MotionSolution, joint: str) -> np.ndarray:
    """|R| of a joint per frame [N] (NaN on frames without a solution)."""
    r = sol.reactions[joint]
    return np.hypot(r[:, 0], r[:, 1])


def infeasible(sol: MotionSolution) -> int:
    """Number of frames whose status is not 'optimal'."""
    return int(np.sum(sol.status != "optimal"))


def figure_axes(nrows: int, ncols: int = 1, height: float = 2.6, width: float = 9.0):
    """A matplotlib figure (Agg backend) and a flat list of its axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        nrows, ncols, figsize=(width, height * nrows + 0.8), sharex=True, squeeze=False
    )
    flat = list(axes.ravel())
    for ax in flat:
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        ax.grid(True, lw=0.4, alpha=0.5)
    return fig, flat


def save_figure(fig, path: Path, title: str) -> Path:
    """Title the figure (marked SYNTHETIC), save it as PNG and close it."""
    import matplotlib.pyplot as plt

    fig.suptitle(f"{title}\n(SYNTHETIC motion; the paper's recording is not available)")
    for ax in fig.axes:  # a nearly constant curve (a muscle at its bound) gets a 1 N window
        if ax.get_yscale() != "linear":
            continue
        lo, hi = ax.get_ylim()
        if hi - lo < 1e-6 * max(abs(lo), abs(hi), 1.0):
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - 1.0, mid + 1.0)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fmt_num(x: float, unit: str = "") -> str:
    """A number for the report: 3 significant digits, with its unit."""
    if x is None or not np.isfinite(x):
        s = "n/a"
    elif x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e5):
        s = f"{x:.2e}"
    else:
        s = f"{x:.4g}"
    return f"{s} {unit}".strip()
