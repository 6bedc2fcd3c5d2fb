"""OpenSim's own view of an exported model: path lengths and moment arms at given postures.

Run in a subprocess (it imports ``opensim``)::

    python -m symbio.opensim.probe MODEL.osim POSTURES.json OUT.json

``POSTURES.json`` is a list of {coordinate: value [rad]}; ``OUT.json`` gets, per posture,
``{"length": {muscle: l}, "moment_arm": {muscle: {coordinate: r}}}`` with OpenSim's
``getLength`` and ``computeMomentArm`` (which is −∂l/∂q, like symbio's moment arm).
"""

from __future__ import annotations

import json
import sys


def probe(osim_file: str, postures: list[dict[str, float]]) -> list[dict]:
    import opensim as osim

    from symbio.opensim.export import no_log_file

    no_log_file()
    om = osim.Model(osim_file)
    state = om.initSystem()
    coords = {
        c.getName(): c
        for c in (om.getCoordinateSet().get(i) for i in range(om.getCoordinateSet().getSize()))
    }
    forces = om.getForceSet()
    paths = []
    for i in range(forces.getSize()):
        f = forces.get(i)
        act = osim.PathActuator.safeDownCast(f)
        if act is not None:
            paths.append((f.getName(), act.getGeometryPath()))
    out = []
    for posture in postures:
        for name, value in posture.items():
            coords[name].setValue(state, float(value), False)
        om.assemble(state)
        om.realizePosition(state)
        out.append(
            {
                "length": {n: gp.getLength(state) for n, gp in paths},
                "moment_arm": {
                    n: {c: gp.computeMomentArm(state, coords[c]) for c in coords} for n, gp in paths
                },
            }
        )
    return out


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    with open(args[1]) as fh:
        postures = json.load(fh)
    result = probe(args[0], postures)
    from symbio.atomic import write_text

    write_text(args[2], json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
