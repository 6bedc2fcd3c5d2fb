"""External loads given with a motion, as OpenSim's tools take them (issue 16): an
``ExternalLoads`` XML file naming, per ``ExternalForce``, the body it is applied to and the
columns of its force, point and torque in a data file (a ``.mot``/``.sto``, typically
ground reaction forces, centres of pressure and free moments).

Read into the values of a model's ``[external_loads.NAME]`` (:class:`symbio.model.
ExternalLoad`) at the motion's frames: per load F_x, F_y, P_x, P_y, M_z in the global frame
(OpenSim's ground X, Y are symbio's x, y; its Z axis is the plane's normal). An
ExternalForce matches a model load of its name, else the one load on its body. Forces and
points must be expressed in ground. The out-of-plane parts (F_z, the torque's x and y) do
no work in a planar model and are left out; the notes say how large they were. The data
are interpolated at the motion's times as OpenSim's ExternalForce interpolates them: the
natural cubic spline through the samples (its ``GCVSpline`` of degree 3 with no smoothing;
linear for two or three samples, a constant for one); they are not filtered, as in
OpenSim's tools. A force switched off
(``<appliesForce>false</appliesForce>``, OpenSim 3's ``<isDisabled>true</isDisabled>``) is
left out; a model load whose only force is switched off is zero, and the notes say so.

The XML is data: no DOCTYPE or entity declarations are accepted (refused by the parser, in
any encoding), and files over 10 MB are refused.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from symbio.model import Model
from symbio.motion.errors import MotionError
from symbio.motion.formats.sto import read_sto_table

__all__ = ["read_external_loads"]

#: the largest ExternalLoads XML file read [bytes]
MAX_XML_BYTES = 10_000_000


def _text(el: ET.Element, tag: str, default: str | None = None) -> str | None:
    child = el.find(tag)
    if child is None or child.text is None:
        return default
    return child.text.strip()


def _applies(force: ET.Element) -> bool:
    """Whether an ExternalForce is switched on (OpenSim 4's ``appliesForce``, 3's
    ``isDisabled``)."""
    applies = (_text(force, "appliesForce", "true") or "true").lower()
    disabled = (_text(force, "isDisabled", "false") or "false").lower()
    return applies != "false" and disabled != "true"


def _parse(data: bytes, where: str) -> ET.Element:
    """The XML tree. A first pass with expat refuses DOCTYPE and entity declarations (in
    whatever encoding the file is); only then is the tree built."""
    from xml.parsers import expat

    def refuse(*_args) -> None:
        raise MotionError("a DOCTYPE or entity declaration: not accepted in an "
                          "ExternalLoads file (it is data)", file=where)

    scan = expat.ParserCreate()
    scan.StartDoctypeDeclHandler = refuse
    scan.EntityDeclHandler = refuse
    try:
        scan.Parse(data, True)
        return ET.fromstring(data)
    except (expat.ExpatError, ET.ParseError) as exc:
        raise MotionError(f"not well-formed XML: {exc}", file=where) from None


def _interpolate(ts: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """OpenSim's ExternalForce interpolation of data columns ``values`` (samples, columns):
    a constant (one sample), linear (two or three), else the natural cubic spline
    (GCVSpline of degree 3 without smoothing: knots at the samples, zero second derivative
    at both ends) — each column on its own, all columns in one solve."""
    if ts.size == 1:
        return np.broadcast_to(values[:1], (t.size, values.shape[1])).copy()
    if ts.size < 4:
        return np.column_stack([np.interp(t, ts, v) for v in values.T])
    from symbio.motion.spline import natural_cubic_spline

    return natural_cubic_spline(ts, values)(t)


def read_external_loads(
    path: str | os.PathLike, model: Model, t: np.ndarray
) -> tuple[np.ndarray, str]:
    """(values (K, 5 · loads), notes): the external loads of ``model`` at times ``t`` from
    the ExternalLoads XML ``path`` (its ``datafile`` relative to it). Raises
    :class:`MotionError` naming the file and what is wrong."""
    path = Path(path)
    where = str(path)
    if not model.external_loads:
        raise MotionError(f"model '{model.name}' declares no [external_loads.NAME] to apply "
                          "these loads to", file=where)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise MotionError("not a regular file", file=where)
        if size > MAX_XML_BYTES:
            raise MotionError(f"{size} bytes: an ExternalLoads file is at most "
                              f"{MAX_XML_BYTES} bytes", file=where)
        data = path.read_bytes()
    except OSError as exc:
        raise MotionError(f"cannot read it: {exc.strerror or exc}", file=where) from None
    root = _parse(data, where)
    loads_el = root if root.tag == "ExternalLoads" else root.find("ExternalLoads")
    if loads_el is None:
        raise MotionError("no <ExternalLoads> element", file=where)
    datafile = _text(loads_el, "datafile")
    if not datafile:
        raise MotionError("<ExternalLoads> names no <datafile>", file=where)
    data_path = (path.parent / datafile) if not Path(datafile).is_absolute() else Path(datafile)
    every = list(loads_el.iter("ExternalForce"))
    forces = [f for f in every if _applies(f)]
    by_name = {e.name: e for e in model.external_loads}
    matched: dict[str, ET.Element] = {}
    switched_off = {f.get("name", "") for f in every if not _applies(f)} | {
        _text(f, "applied_to_body", "") for f in every if not _applies(f)}
    for f in forces:
        name, body = f.get("name", ""), _text(f, "applied_to_body", "")
        target = by_name.get(name)
        if target is None:
            on_body = [e for e in model.external_loads if body in (e.body, e.applied_to)]
            if len(on_body) != 1:
                raise MotionError(
                    f"ExternalForce '{name}' on body '{body}': the model has no external "
                    f"load named '{name}' and {len(on_body)} on that body; it has "
                    + ", ".join(f"{e.name} (on {e.body})" for e in model.external_loads),
                    file=where)
            target = on_body[0]
        if body not in (target.body, target.applied_to):
            raise MotionError(f"ExternalForce '{name}' is applied to '{body}', the model's "
                              f"external load '{target.name}' to '{target.body}'", file=where)
        if target.name in matched:
            raise MotionError(f"two ExternalForces for the model's load '{target.name}'",
                              file=where)
        for tag in ("force_expressed_in_body", "point_expressed_in_body"):
            frame = _text(f, tag, "ground") or "ground"
            if frame.lower() != "ground":
                raise MotionError(f"ExternalForce '{name}': {tag} is '{frame}'; only loads "
                                  "expressed in ground are read", file=where)
        matched[target.name] = f
    missing = [e.name for e in model.external_loads if e.name not in matched
               and not ({e.name, e.body} & switched_off)]
    if missing:
        raise MotionError(f"no ExternalForce for the model's external load(s) "
                          f"{', '.join(missing)}", file=where)
    table = read_sto_table(data_path)
    src = str(data_path)
    t = np.asarray(t, dtype=float)
    # a frame may sit a fraction of a sample outside the data (OpenSim's resampled grid
    # starts 5e-7 s before subject01's data): the end pieces extend to half a step
    slack = 0.5 * float(np.min(np.diff(table.t))) if table.t.size > 1 else 1e-9
    if t.size and (t[0] < table.t[0] - slack or t[-1] > table.t[-1] + slack):
        raise MotionError(f"the loads cover {table.t[0]:g}..{table.t[-1]:g} s, the motion "
                          f"{t[0]:g}..{t[-1]:g} s", file=src)

    # every column the loads use, checked, then interpolated together
    wanted: list[str] = []
    for e in model.external_loads:
        if e.name not in matched:
            continue
        f = matched[e.name]
        fid, pid, tid = (_text(f, k, "") or "" for k in
                         ("force_identifier", "point_identifier", "torque_identifier"))
        for key, ident in (("force_identifier", fid), ("point_identifier", pid)):
            if not ident:
                raise MotionError(f"ExternalForce '{f.get('name', '')}' has no <{key}>: "
                                  "symbio needs the force and its point of application",
                                  file=where)
        labels = [fid + "x", fid + "y", pid + "x", pid + "y"] + ([tid + "z"] if tid else [])
        wanted += [lb for lb in labels if lb not in wanted]
        wanted += [lb for lb in (fid + "z", tid + "x", tid + "y")
                   if lb in table.columns and lb not in wanted]
    for label in wanted:
        if label not in table.columns:
            raise MotionError(f"no column '{label}' (named by {where})", file=src)
        if not np.all(np.isfinite(np.asarray(table.columns[label], dtype=float))):
            raise MotionError(f"column '{label}' is not finite on every row", file=src)
    raw = np.column_stack([np.asarray(table.columns[lb], dtype=float) for lb in wanted]) \
        if wanted else np.zeros((table.t.size, 0))
    at_t = _interpolate(table.t, raw, t) if wanted else np.zeros((t.size, 0))
    interpolated = {lb: at_t[:, i] for i, lb in enumerate(wanted)}

    def column(label: str) -> np.ndarray:
        return interpolated[label]

    out, notes = [], []
    for e in model.external_loads:
        if e.name not in matched:  # its ExternalForce is switched off
            out.append(np.zeros((t.size, 5)))
            notes.append(f"{e.name} on {e.body}: switched off in the file (zero)")
            continue
        f = matched[e.name]
        fid, pid, tid = (_text(f, k, "") or "" for k in
                         ("force_identifier", "point_identifier", "torque_identifier"))
        cols = [column(fid + "x"), column(fid + "y"), column(pid + "x"), column(pid + "y"),
                column(tid + "z") if tid else np.zeros_like(t)]
        out.append(np.column_stack(cols))
        off = [np.max(np.abs(column(lbl)), initial=0.0) for lbl in (fid + "z", tid + "x",
                                                                   tid + "y")
               if lbl in table.columns]
        notes.append(f"{e.name} on {e.body} (ExternalForce '{f.get('name', '')}'"
                     + (f"; out-of-plane parts up to {max(off):.4g} N or N m left out"
                        if off else "") + ")")
    values = np.concatenate(out, axis=1) if out else np.zeros((t.size, 0))
    text = (f"external loads from {path.name} (data {data_path.name}, natural cubic splines "
            f"at the motion's frames, as OpenSim's): " + "; ".join(notes))
    return values, text
