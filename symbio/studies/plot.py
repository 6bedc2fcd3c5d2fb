"""``symbio plot``: the forces, activations and joint reactions of a results file against
time (the CSV that ``symbio solve -o`` writes, with its JSON sidecar).

>>> import tempfile, pathlib
>>> from symbio.model import load_model
>>> from symbio.solve import solve_motion
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = solve_motion(load_model("upper_limb"), "synthetic").save(d / "r.csv")
>>> plot_results(d / "r.csv", d / "r.svg").name
'r.svg'
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from symbio.studies.figures import FIGURE_FORMATS, figure_axes, figure_format, save_figure

__all__ = ["PlotError", "plot_results", "read_results"]


class PlotError(ValueError):
    """A results file that cannot be plotted (named, with what was expected)."""


def read_results(path: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    """The numeric columns of a results CSV (empty cells: NaN) and its sidecar's metadata
    (``{}`` when there is no ``<path>.json``)."""
    path = Path(path)
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise PlotError(f"{path}: cannot read it ({exc})") from None
    if not rows or rows[0][:2] != ["time", "status"]:
        raise PlotError(f"{path}: expected a results CSV of symbio solve (columns time, "
                        "status, ...)")
    head, body = rows[0], rows[1:]
    cols: dict[str, np.ndarray] = {}
    for i, name in enumerate(head):
        if name == "status":
            continue
        try:
            cols[name] = np.array([float(r[i]) if r[i] != "" else math.nan for r in body])
        except (ValueError, IndexError):
            raise PlotError(f"{path}: column '{name}' holds a value that is not a number") from None
    meta: dict = {}
    sidecar = Path(str(path) + ".json")
    if sidecar.is_file():
        try:
            meta = json.loads(sidecar.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise PlotError(f"{sidecar}: not a JSON sidecar ({exc})") from None
    return cols, meta


def plot_results(path: str | Path, out: str | Path) -> Path:
    """Draw the muscle forces, activations F/F_max (when the sidecar gives F_max) and the
    joint reactions' magnitudes of a results CSV against time into ``out`` (PNG, PDF or
    SVG by its suffix). Returns the file written."""
    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in FIGURE_FORMATS:
        raise PlotError(f"{out}: figures are written as {', '.join(FIGURE_FORMATS)}, "
                        f"not {out.suffix or 'a file without an extension'}")
    cols, meta = read_results(path)
    t = cols["time"]
    forces = {c[2:]: v for c, v in cols.items() if c.startswith("F_")}
    f_max = {m: d.get("F_max") for m, d in meta.get("muscles", {}).items()}
    joints = sorted({c[2:-2] for c in cols if c.startswith("R_") and c[-2:] in ("_x", "_y")},
                    key=lambda j: list(cols).index(f"R_{j}_x"))
    panels = 1 + bool(f_max) + bool(joints)
    fig, axes = figure_axes(panels, height=2.8)
    ax = iter(axes)
    a = next(ax)
    for m, v in forces.items():
        a.plot(t, v, label=m)
    a.set_ylabel("muscle force F [N]")
    a.legend(fontsize=8)
    if f_max:
        a = next(ax)
        for m, v in forces.items():
            if f_max.get(m):
                a.plot(t, v / f_max[m], label=m)
        a.set_ylabel("activation F / F_max")
        a.legend(fontsize=8)
    if joints:
        a = next(ax)
        for j in joints:
            a.plot(t, np.hypot(cols[f"R_{j}_x"], cols[f"R_{j}_y"]), label=f"|R_{j}|")
        a.set_ylabel("joint reaction |R| [N]")
        a.legend(fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    what = ", ".join(str(meta.get(k)) for k in ("model", "cost", "coordinates") if meta.get(k))
    title = f"{Path(path).name}" + (f" ({what})" if what else "")
    with figure_format(fmt):
        return save_figure(fig, out, title, synthetic=bool(meta.get("synthetic", False)))
