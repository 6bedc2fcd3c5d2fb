"""``symbio draw``: a picture of the model — segments, joints, the support, markers and
every muscle's line of action (points paths through their via points; effective paths as
their origin and, at each joint they cross, the circle of radius |r(θ)| their line of
action is tangent to) — at a posture, or animated over a motion (GIF).

>>> import tempfile, pathlib
>>> from symbio.model import load_model
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> draw_model(load_model("upper_limb"), d / "m.svg", {"E": 1.2}).name
'm.svg'
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from symbio.atomic import replacing_path
from symbio.geometry.frames import Frames, frames_from_relative_angles
from symbio.model import Model
from symbio.studies.figures import FIGURE_FORMATS, figure_format, save_figure

__all__ = ["DRAW_FORMATS", "DrawError", "draw_model", "model_shapes"]

#: picture formats: the figure formats, and GIF for an animation over a motion
DRAW_FORMATS = (*FIGURE_FORMATS, "gif")
MAX_GIF_FRAMES = 60


class DrawError(ValueError):
    """A drawing that cannot be made (an unknown format, ...)."""


def model_shapes(
    model: Model, theta: Mapping[str, float], support: Sequence[float] | None = None
) -> dict:
    """Global coordinates [m] of what :func:`draw_model` draws at relative joint angles
    ``theta`` (joint → rad; missing joints at 0): ``segments`` (name → 2×2, proximal and
    distal end), ``joints`` and ``markers`` (name → point), ``support`` (point), and
    ``muscles`` (name → {"line": k×2 polyline} for points paths, or {"origin": point,
    "circles": [(centre, radius)]} for effective paths)."""
    f: Frames = frames_from_relative_angles(model, theta, support)
    shapes: dict = {
        "support": np.array(f[model.support.name].origin, float),
        "segments": {},
        "joints": {j.name: np.array(f.joint_centre(j.name), float) for j in model.joints},
        "markers": {m.name: np.array(f.point(m.body, m.at), float) for m in model.markers},
        "muscles": {},
    }
    for s in model.segments:
        shapes["segments"][s.name] = np.array(
            [f.point(s.name, (0.0, 0.0)), f.point(s.name, (s.length, 0.0))], float
        )
    for m in model.muscles:  # each path class says what of it a drawing shows
        sketch = m.path.sketch(f, dict(theta))
        if "line" in sketch:
            sketch["line"] = np.array(sketch["line"], float)
        if "origin" in sketch:
            sketch["origin"] = np.array(sketch["origin"], float)
        sketch["circles"] = [(np.array(c, float), float(r)) for c, r in sketch.get("circles", [])]
        shapes["muscles"][m.name] = sketch
    return shapes


def _draw(ax, model: Model, shapes: dict, labels: bool = True) -> list:
    """Draw ``shapes`` on ``ax``; returns the artists (for an animation)."""
    from matplotlib.patches import Circle

    artists = []
    for name, seg in shapes["segments"].items():
        (line,) = ax.plot(seg[:, 0], seg[:, 1], "-", color="0.25", lw=4, solid_capstyle="round",
                          zorder=2)
        artists.append(line)
        if labels:
            mid = seg.mean(axis=0)
            artists.append(ax.annotate(name, mid, xytext=(6, 6), textcoords="offset points",
                                       fontsize=8, color="0.25"))
    sup = shapes["support"]
    artists += ax.plot([sup[0]], [sup[1]], "s", color="k", ms=9, zorder=3,
                       label=f"support {model.support.name}")
    for name, p in shapes["joints"].items():
        artists += ax.plot([p[0]], [p[1]], "o", color="w", mec="k", ms=7, zorder=4)
        if labels:
            artists.append(ax.annotate(name, p, xytext=(-12, -12), textcoords="offset points",
                                       fontsize=8))
    for k, (name, shape) in enumerate(shapes["muscles"].items()):
        color = f"C{k % 10}"
        if "line" in shape:
            ln = shape["line"]
            artists += ax.plot(ln[:, 0], ln[:, 1], "-", color=color, lw=1.4, marker=".",
                               ms=5, zorder=5, label=name)
        else:
            o = shape["origin"]
            artists += ax.plot([o[0]], [o[1]], "D", color=color, ms=4, zorder=5, label=name)
            for centre, r in shape["circles"]:
                circle = Circle(centre, r, fill=False, ec=color, lw=1.1, ls="--", zorder=5)
                ax.add_patch(circle)
                artists.append(circle)
    if shapes["markers"]:
        pts = np.array(list(shapes["markers"].values()))
        artists += ax.plot(pts[:, 0], pts[:, 1], "x", color="k", ms=6, zorder=6,
                           label="markers")
    return artists


def _limits(all_shapes: list[dict]) -> tuple[tuple[float, float], tuple[float, float]]:
    pts = []
    for s in all_shapes:
        pts += [s["support"], *s["joints"].values(), *s["markers"].values()]
        pts += [p for seg in s["segments"].values() for p in seg]
        for m in s["muscles"].values():
            pts += list(m.get("line", [])) + ([m["origin"]] if "origin" in m else [])
            for c, r in m.get("circles", []):
                pts += [c + r, c - r]
    pts = np.array(pts, float)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * float(max(hi - lo)) + 0.02
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def draw_model(
    model: Model,
    out: str | Path,
    theta: Mapping[str, float] | None = None,
    *,
    motion=None,
    synthetic: bool | None = None,
) -> Path:
    """Draw ``model`` at ``theta`` (joint → rad; default its reference posture) into
    ``out`` (PNG, PDF or SVG by suffix), or — with ``motion``, a
    :class:`~symbio.motion.Trajectory` — animate it over the motion into a GIF (at most
    :data:`MAX_GIF_FRAMES` frames, evenly spaced). Returns the file written."""
    from symbio.studies.figures import figure_axes

    out = Path(out)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in DRAW_FORMATS:
        raise DrawError(f"{out}: pictures are written as {', '.join(DRAW_FORMATS)}, "
                        f"not {out.suffix or 'a file without an extension'}")
    if motion is not None and fmt != "gif":
        raise DrawError(f"{out}: a drawing over a motion is an animation: write a .gif")
    if motion is None and fmt == "gif":
        raise DrawError(f"{out}: a .gif animates a motion: give one (--motion)")
    if motion is None:
        posture = {**model.reference_posture, **(theta or {})}
        shapes = model_shapes(model, posture)
        fig, (ax,) = figure_axes(1, height=5.0, width=6.5)
        _draw(ax, model, shapes)
        xl, yl = _limits([shapes])
        ax.set(xlim=xl, ylim=yl, aspect="equal", xlabel="x [m]", ylabel="y [m]")
        ax.legend(fontsize=8)
        angles = ", ".join(f"{j.name} {np.degrees(posture.get(j.name, 0.0)):.0f}°"
                           for j in model.joints)
        with figure_format(fmt):
            return save_figure(fig, out, f"model '{model.name}' at {angles}",
                               synthetic=bool(synthetic))
    return _animate(model, out, motion)


def _animate(model: Model, out: Path, traj) -> Path:
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    names = list(traj.joint_names)
    frames = np.unique(np.linspace(0, len(traj.t) - 1, min(MAX_GIF_FRAMES, len(traj.t)))
                       .round().astype(int))
    support = getattr(traj, "r_S", None)
    shapes = [
        model_shapes(model, dict(zip(names, traj.theta[k], strict=True)),
                     None if support is None else support[k])
        for k in frames
    ]
    fig = Figure(figsize=(6.0, 5.5))
    ax = fig.subplots()
    xl, yl = _limits(shapes)
    title = f"model '{model.name}'" + (" — SYNTHETIC motion" if traj.synthetic else "")

    def update(i: int):
        ax.clear()
        ax.set(xlim=xl, ylim=yl, aspect="equal", xlabel="x [m]", ylabel="y [m]")
        ax.grid(True, lw=0.4, alpha=0.5)
        ax.set_title(f"{title}\nt = {traj.t[frames[i]]:.3f} s", fontsize=9)
        return _draw(ax, model, shapes[i], labels=False)

    anim = FuncAnimation(fig, update, frames=len(frames), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    with replacing_path(out, suffix=".gif") as tmp:  # Pillow picks the format by suffix
        anim.save(str(tmp), writer=PillowWriter(fps=15))
    return out
