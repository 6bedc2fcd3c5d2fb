"""OpenSim's InverseDynamicsTool on an exported model and a motion (.mot), for comparison
with ``symbio id``. Run in a subprocess (it imports ``opensim``)::

    python -m symbio.opensim.id_tool MODEL.osim MOTION.mot OUT.sto [LOADS.xml]

No low-pass filter (cutoff −1); every actuator excluded (the generalized forces are the
joint torques the muscles must provide); the coordinates splined by OpenSim's own
GCVSpline of degree 5 (q̇ and q̈ its derivatives); with LOADS.xml, OpenSim's external
loads (an ExternalLoads file and its data). Writes OUT.sto (``<coord>_moment``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def inverse_dynamics(osim_file: str, motion: str, out: str, loads: str | None = None) -> float:
    """Run the tool; return its wall time [s]."""
    import opensim as osim

    from symbio.opensim.export import no_log_file

    no_log_file()
    table = osim.Storage(motion)
    out_path = Path(out).resolve()
    tool = osim.InverseDynamicsTool()
    tool.setName("id")
    tool.setModelFileName(str(Path(osim_file).resolve()))
    tool.setCoordinatesFileName(str(Path(motion).resolve()))
    tool.setLowpassCutoffFrequency(-1)
    tool.setStartTime(table.getFirstTime())
    tool.setEndTime(table.getLastTime())
    excluded = osim.ArrayStr()
    excluded.append("Actuators")
    tool.setExcludedForces(excluded)
    if loads:
        tool.setExternalLoadsFileName(str(Path(loads).resolve()))
    tool.setResultsDir(str(out_path.parent))
    tool.setOutputGenForceFileName(out_path.name)
    setup = out_path.with_name(out_path.stem + "_setup.xml")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    tool.printToXML(str(setup))
    start = time.perf_counter()
    osim.InverseDynamicsTool(str(setup)).run()
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    elapsed = inverse_dynamics(*args)
    print(f"inverse dynamics: {elapsed:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
