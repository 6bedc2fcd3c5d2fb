"""Angle columns of a :class:`~symbio.motion.formats._common.Table` (angle CSV, OpenSim
.sto/.mot) resolved against a model: joint names are relative angles θ, segment names
absolute angles φ, ``<support>_x``/``<support>_y`` the support origin [m]; a name a
joint declares in its ``coordinates`` (an OpenSim coordinate name, with its sign and
offset) is that joint's angle.

Unlike OpenSim, which ignores a .sto column that matches no coordinate (with only a
warning) and trusts whatever ``inDegrees`` says, the angle readers reject unknown columns
(name them in ``ignore`` to skip them) and need ``inDegrees`` stated — in the header, or by
the caller when the header has none (../shared/DESIGN.md, "Known behaviour").
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Literal

import numpy as np

from symbio.model import Coordinate, Model
from symbio.motion.data import AngleData
from symbio.motion.errors import MotionError
from symbio.motion.formats._common import Table, _flag_meta, _yes_no

_OPENSIM_VALUE = re.compile(r"/jointset/[^/]+/([^/]+)/value")


def _degrees(tab: Table, in_degrees: bool | None) -> bool:
    line = tab.meta_lines.get("inDegrees")
    header = None
    if "inDegrees" in tab.meta:
        header = _yes_no(tab.meta["inDegrees"], file=tab.path, line=line, key="inDegrees")
    if header is None and in_degrees is None:
        raise MotionError(
            "the header has no inDegrees=yes|no line; say which: --in-degrees or "
            "--in-radians (Python: in_degrees=True|False), or write an inDegrees=yes|no "
            "header line (CSV: a first line '# inDegrees=yes') — a wrong guess would scale "
            "the angles by 57.3",
            file=tab.path,
        )
    if header is not None and in_degrees is not None and header != in_degrees:
        raise MotionError(
            f"the header says inDegrees={'yes' if header else 'no'} but "
            f"{'--in-degrees' if in_degrees else '--in-radians'} (in_degrees={in_degrees}) "
            "was given",
            file=tab.path,
            line=line,
        )
    return header if header is not None else bool(in_degrees)


def coordinate_names(model: Model) -> dict[str, tuple[str, Coordinate]]:
    """Every name the model's joints declare in ``coordinates``: name → (joint, map)."""
    return {c.name: (j.name, c) for j in model.joints for c in j.coordinates}


def parse_map(spec: str) -> tuple[str, tuple[str, Coordinate]]:
    """One ``--map`` value: ``NAME=JOINT[:SIGN[:OFFSET_DEG]]`` (θ = SIGN · value +
    OFFSET). ValueError otherwise.

    >>> parse_map("ankle_angle_r=ankle:1:90")[1][1].offset  # doctest: +ELLIPSIS
    1.5707963...
    """
    name, eq, rest = spec.partition("=")
    parts = rest.split(":")
    rule = "expected NAME=JOINT, NAME=JOINT:SIGN or NAME=JOINT:SIGN:OFFSET_DEG (SIGN 1 or -1)"
    if not eq or not name.strip() or not parts[0].strip() or len(parts) > 3:
        raise ValueError(f"--map {spec}: {rule}")
    try:
        sign = float(parts[1]) if len(parts) > 1 else 1.0
        offset = math.radians(float(parts[2])) if len(parts) > 2 else 0.0
    except ValueError:
        raise ValueError(f"--map {spec}: {rule}") from None
    if sign not in (1.0, -1.0) or not math.isfinite(offset):
        raise ValueError(f"--map {spec}: {rule}")
    return name.strip(), (parts[0].strip(), Coordinate(name.strip(), sign, offset))


def angles_from_table(
    tab: Table,
    model: Model,
    *,
    in_degrees: bool | None = None,
    kind: Literal["relative", "absolute"] | None = None,
    ignore: Iterable[str] = (),
    names: Mapping[str, tuple[str, Coordinate]] | None = None,
) -> AngleData:
    """Resolve a table's columns against ``model``: joint names (or OpenSim
    ``/jointset/<joint>/<coordinate>/value`` with the coordinate named after the joint) are
    relative angles θ, segment names absolute angles φ, ``<support>_x``/``<support>_y`` the
    support origin [m]. A name a joint declares in its ``coordinates`` (or that ``names``
    maps: column → (joint, :class:`~symbio.model.Coordinate`)) is that joint's angle,
    θ = sign · value + offset. Any other column is an error unless listed in ``ignore``."""
    deg = _degrees(tab, in_degrees)
    aliases = coordinate_names(model)
    for col, (joint, coord) in (names or {}).items():
        if joint not in {j.name for j in model.joints}:
            raise MotionError(
                f"--map {col}={joint}: model '{model.name}' has no joint '{joint}' "
                f"(its joints: {', '.join(j.name for j in model.joints)})",
                file=tab.path,
            )
        aliases[col] = (joint, coord)
    mapped: dict[str, tuple[str, Coordinate]] = {}  # joint → (column, its map)
    joints = [model.parent_joint(s.name).name for s in model.segments]
    segments = [s.name for s in model.segments]
    support_cols = model.support.columns
    ignore = set(ignore)
    found: dict[str, dict[str, np.ndarray]] = {"relative": {}, "absolute": {}}
    support: dict[str, np.ndarray] = {}
    unknown: list[str] = []
    given: dict[tuple[str, str], str] = {}  # (kind, angle) → the column that gave it
    rate_cols: dict[str, np.ndarray] = {}

    def take(which: str, key: str, col: str, values: np.ndarray) -> None:
        if (which, key) in given:
            what = "joint" if which == "relative" else "segment"
            raise MotionError(
                f"columns '{given[which, key]}' and '{col}' both give the angle of {what} "
                f"'{key}'",
                file=tab.path, line=tab.header_line, column=col,
            )
        given[which, key] = col
        found[which][key] = values

    for col, values in tab.columns.items():
        if col in ignore:
            continue
        m = _OPENSIM_VALUE.fullmatch(col)
        name = m.group(1) if m else col
        alias = aliases.get(col) or aliases.get(name)  # the whole column, or its coordinate
        if alias is not None and kind != "absolute":
            joint, coord = alias
            take("relative", joint, col, values)
            mapped[joint] = (col, coord)
            continue
        is_joint, is_segment = name in joints, name in segments
        if name in support_cols:
            support[name] = values
        elif is_joint and (kind == "relative" or (kind is None and not is_segment)):
            take("relative", name, col, values)
        elif is_segment and (kind == "absolute" or (kind is None and not is_joint)):
            take("absolute", name, col, values)
        elif is_joint and is_segment:
            raise MotionError(
                f"'{name}' names both a joint and a segment; pass kind='relative' or 'absolute'",
                file=tab.path,
                line=tab.header_line,
                column=col,
            )
        elif col.endswith(("_d", "_dd")):  # a rate of a column: resolved below
            rate_cols[col] = values
        else:
            unknown.append(col)
    rates, support_rates = _rates(tab, rate_cols, given, support_cols, support, unknown)
    expected = {"relative": joints, "absolute": segments}
    if unknown:
        want = expected[kind] if kind else joints + segments
        raise MotionError(
            f"unknown column(s) {', '.join(repr(c) for c in unknown)} (OpenSim would ignore "
            f"them silently); expected joint names {joints} (relative angles) or segment names "
            f"{segments} (absolute angles) of model '{model.name}', {list(support_cols)} for the "
            "support [m]; map other names to joints (--map NAME=JOINT, or the joint's "
            "'coordinates' in the model file) or leave columns out (--ignore COL; Python: "
            f"ignore=); accepted here: {want}",
            file=tab.path,
            line=tab.header_line,
            column=unknown[0],
        )
    if found["relative"] and found["absolute"]:
        raise MotionError(
            f"mixes relative angles (joints {list(found['relative'])}) and absolute angles "
            f"(segments {list(found['absolute'])}); use one kind",
            file=tab.path,
            line=tab.header_line,
        )
    which = kind or ("absolute" if found["absolute"] else "relative")
    missing = [n for n in expected[which] if n not in found[which]]
    if missing:
        raise MotionError(
            f"no column for {which} angle(s) {missing}; model '{model.name}' needs "
            f"{expected[which]} ({'joints' if which == 'relative' else 'segments'})",
            file=tab.path,
            line=tab.header_line,
            column=missing[0],
        )
    if len(support) == 1:
        have = next(iter(support))
        other = support_cols[1] if have == support_cols[0] else support_cols[0]
        raise MotionError(
            f"support column {have} without {other}",
            file=tab.path,
            line=tab.header_line,
            column=other,
        )
    angles = {n: (np.deg2rad(v) if deg else v) for n, v in found[which].items()}
    written = dict(angles)  # as the file gives them (the unit check looks at these)
    for joint, (_, coord) in mapped.items():  # θ = sign · value + offset
        angles[joint] = coord.to_theta(angles[joint])
    if rates is not None:
        if set(rates) != set(found[which]):
            missing = sorted(set(found[which]) - set(rates))
            raise MotionError(
                f"velocity and acceleration columns (<angle>_d, <angle>_dd) are given for "
                f"{sorted(rates)} but not for {missing}: give them for every angle, or none",
                file=tab.path, line=tab.header_line,
            )
        scale = (math.pi / 180.0) if deg else 1.0
        for n, (d, dd) in list(rates.items()):
            sign = mapped[n][1].sign if n in mapped else 1.0  # an offset has no rate
            rates[n] = (sign * scale * d, sign * scale * dd)
    notes = tab.meta.get("notes", "")
    r_S = np.column_stack([support[c] for c in support_cols]) if support else None
    if r_S is None and model.support.motion == "prescribed":
        held = f"support held at its nominal position (no {support_cols[0]}/{support_cols[1]})"
        notes = "; ".join(p for p in (notes, held) if p)
    return AngleData(
        t=tab.t,
        angles=angles,
        kind=which,
        support=r_S,
        synthetic=_flag_meta(tab, "synthetic"),
        source=tab.path,
        notes=notes,
        in_degrees=deg,
        written=written if mapped else None,
        rates=rates,
        support_rates=support_rates,
    )


def _rates(tab: Table, rate_cols, given, support_cols, support, unknown):
    """The velocity and acceleration columns (``<column>_d``, ``<column>_dd`` of an angle or
    support column): ({angle: (d, dd)} or None, (r_S_d, r_S_dd) or None); columns that are
    the rate of nothing go to ``unknown``."""
    by_column = {col: key for (_, key), col in given.items()}
    found: dict[str, dict[str, np.ndarray]] = {"_d": {}, "_dd": {}}
    sup: dict[str, dict[str, np.ndarray]] = {"_d": {}, "_dd": {}}
    for col, values in rate_cols.items():
        suffix = "_dd" if col.endswith("_dd") else "_d"
        base = col[: -len(suffix)]
        if base in by_column:
            found[suffix][by_column[base]] = values
        elif base in support_cols:
            sup[suffix][base] = values
        else:
            unknown.append(col)
    if not found["_d"] and not found["_dd"]:
        if sup["_d"] or sup["_dd"]:
            raise MotionError("support velocity/acceleration columns without the angles' ones",
                              file=tab.path, line=tab.header_line)
        return None, None
    if set(found["_d"]) != set(found["_dd"]):
        odd = sorted(set(found["_d"]) ^ set(found["_dd"]))
        raise MotionError(
            f"velocities and accelerations must come together: {odd} have only one of "
            "<angle>_d, <angle>_dd",
            file=tab.path, line=tab.header_line,
        )
    rates = {n: (found["_d"][n], found["_dd"][n]) for n in found["_d"]}
    support_rates = None
    if support:
        need = [c + s for c in support_cols for s in ("_d", "_dd")]
        have = [c + s for s in ("_d", "_dd") for c in sup[s]]
        if sorted(have) != sorted(need):
            raise MotionError(
                f"an exact motion (velocities and accelerations given) needs the support's "
                f"too: columns {need}",
                file=tab.path, line=tab.header_line,
            )
        support_rates = tuple(
            np.column_stack([sup[s][c] for c in support_cols]) for s in ("_d", "_dd")
        )
    return rates, support_rates
