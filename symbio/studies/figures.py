"""Figures of the studies, drawn with matplotlib's object-oriented API: no backend is
chosen (or changed) for the user, and nothing draws on a screen."""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Iterator
from pathlib import Path

from symbio.atomic import replacing_path

__all__ = ["FIGURE_FORMATS", "figure_axes", "figure_format", "save_figure"]

#: the formats figures are written in (the file's suffix follows the format)
FIGURE_FORMATS = ("png", "pdf", "svg")
_FORMAT: contextvars.ContextVar[str] = contextvars.ContextVar("figure_format", default="png")


@contextlib.contextmanager
def figure_format(fmt: str) -> Iterator[None]:
    """Within the block, :func:`save_figure` writes ``fmt`` (png, pdf or svg), the file's
    suffix changed to match."""
    if fmt not in FIGURE_FORMATS:
        raise ValueError(f"figure format {fmt!r}: expected one of {', '.join(FIGURE_FORMATS)}")
    token = _FORMAT.set(fmt)
    try:
        yield
    finally:
        _FORMAT.reset(token)


def _legends_outside(fig) -> None:
    """Every legend to the right of its axes, so that it covers no curve."""
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is None:
            continue
        handles, labels = legend.legend_handles, [t.get_text() for t in legend.get_texts()]
        size = legend.get_texts()[0].get_fontsize() if labels else 8
        legend.remove()
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  fontsize=size, ncol=1 if len(labels) <= 12 else 2, frameon=False,
                  borderaxespad=0.0)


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
    """Title the figure (marked SYNTHETIC when it is), legends beside the axes, save it
    atomically in the current :func:`figure_format` (PNG by default; ``path``'s suffix
    follows the format) and return the path written."""
    fmt = _FORMAT.get()
    path = Path(path).with_suffix(f".{fmt}")
    _legends_outside(fig)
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
        fig.savefig(tmp, dpi=110, format=fmt, bbox_inches="tight")
    return path
