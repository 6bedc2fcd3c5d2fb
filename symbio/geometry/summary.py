"""A plain-text summary of a model, as printed by ``symbio check``."""

from __future__ import annotations

import math

from symbio.geometry.posture import path_geometry
from symbio.model import Model, content_hash
from symbio.model.text import one_line


def summary(model: Model, posture: dict[str, float] | None = None) -> str:
    """Segments, joints, degrees of freedom and muscles with the joints each crosses and
    its signed moment arm at the reference posture (or ``posture``, relative angles)."""
    ws = max([8] + [len(s.name) + 2 for s in model.segments])
    wj = max([8] + [len(j.name) + 2 for j in model.joints])
    wm = max([6] + [len(m.name) + 2 for m in model.muscles])
    theta = dict(model.reference_posture)
    theta.update(posture or {})
    # free text on one line, without control characters (no terminal escapes)
    lines = [f"model {model.name}" + (f": {one_line(model.title)}" if model.title else "")]
    if model.source:
        lines.append(f"  file {one_line(model.source)}")
    lines.append(f"  content hash {content_hash(model)[:16]}")
    lines.append(
        f"  support {model.support.name} ({model.support.motion}), gravity {model.gravity:g} m/s^2"
    )
    lines.append(f"  degrees of freedom: {model.dof}")
    lines.append("")
    lines.append(f"segments ({len(model.segments)})")
    lines.append(
        f"  {'name':<{ws}}{'mass kg':>9}{'length m':>10}{'xi_C m':>9}{'eta_C m':>9}"
        f"{'J_C kg m^2':>12}"
    )
    for s in model.segments:
        lines.append(
            f"  {s.name:<{ws}}{s.mass:>9.4g}{s.length:>10.4g}{s.com[0]:>9.4g}{s.com[1]:>9.4g}"
            f"{s.inertia:>12.4g}"
        )
    for pm in model.point_masses:
        lines.append(
            f"  + point mass {pm.mass:g} kg on {pm.body} at ({pm.at[0]:g}, {pm.at[1]:g}) m"
        )
    for ld in model.loads:
        lines.append(
            f"  + load ({ld.force[0]:g}, {ld.force[1]:g}) N on {ld.body}"
            f" at ({ld.at[0]:g}, {ld.at[1]:g}) m"
        )
    lines.append("")
    lines.append(f"joints ({len(model.joints)}, hinges)")
    for j in model.joints:
        ref = math.degrees(theta.get(j.name, 0.0))
        lines.append(
            f"  {j.name:<{wj}}{j.parent} -> {j.child}, at ({j.at[0]:g}, {j.at[1]:g}) m on "
            f"{j.parent}; "
            f"range {math.degrees(j.range[0]):g}..{math.degrees(j.range[1]):g} deg; "
            f"reference theta = {ref:g} deg (included {180 - ref:g} deg)"
        )
    lines.append("")
    lines.append(
        f"muscles ({len(model.muscles)}); moment arms in mm at the reference posture, "
        "+ flexor, - extensor"
    )
    lines.append(
        f"  {'name':<{wm}}{'path':<11}{'PCSA mm^2':>10}{'F_max N':>9}  {'sigma MPa':<12}crosses"
    )
    for m in model.muscles:
        arms = []
        geo = path_geometry(model, theta, m)
        for jn in model.crossed_joints(m):
            r = float(geo.moment_arms[jn])
            note = m.path.describe(jn)
            arms.append(f"{jn}: {r * 1e3 + 0.0:+.2f}" + (f" {note}" if note else ""))
        lines.append(
            f"  {m.name:<{wm}}{m.path.type:<11}{m.pcsa * 1e6:>10.5g}{m.force_max:>9.5g}  "
            f"{m.stress_min / 1e6:g}..{m.stress_max / 1e6:g}{'':<4}{'; '.join(arms)}"
            + (f"   [{one_line(m.full_name)}]" if m.full_name else "")
        )
    if model.markers:
        lines.append("")
        lines.append(
            "markers: "
            + ", ".join(
                f"{mk.name} on {mk.body} at ({mk.at[0]:g}, {mk.at[1]:g}) m" for mk in model.markers
            )
        )
    if model.assumptions:
        lines.append("")
        lines.append("assumptions")
        lines.extend(f"  - {one_line(a)}" for a in model.assumptions)
    return "\n".join(lines)
