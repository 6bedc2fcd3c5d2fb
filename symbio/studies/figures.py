"""Figures of the studies, drawn with matplotlib's object-oriented API: no backend is
chosen (or changed) for the user, and nothing draws on a screen."""

from __future__ import annotations

from pathlib import Path

from symbio.atomic import replacing_path

__all__ = ["figure_axes", "save_figure"]


def figure_axes(nrows: int, ncols: int = 1, height: float = 2.6, width: float = 9.0):
    """A matplotlib Figure and a flat list of its axes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height * nrows + 0.8))
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
    flat = list(axes.ravel())
    for ax in flat:
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
        ax.grid(True, lw=0.4, alpha=0.5)
    return fig, flat


def save_figure(fig, path: Path, title: str, synthetic: bool = True) -> Path:
    """Title the figure (marked SYNTHETIC when it is), save it as PNG, atomically."""
    suffix = "\n(SYNTHETIC motion; the paper's recording is not available)" if synthetic else ""
    fig.suptitle(f"{title}{suffix}")
    for ax in fig.axes:  # a nearly constant curve (a muscle at its bound) gets a 1 N window
        if ax.get_yscale() != "linear":
            continue
        lo, hi = ax.get_ylim()
        if hi - lo < 1e-6 * max(abs(lo), abs(hi), 1.0):
            mid = 0.5 * (lo + hi)
            ax.set_ylim(mid - 1.0, mid + 1.0)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    with replacing_path(path) as tmp:  # a temporary name unique per process and thread
        fig.savefig(tmp, dpi=110, format="png")
    return path
