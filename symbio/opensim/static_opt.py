"""OpenSim StaticOptimization of an exported model over a motion (.mot), for comparison
with ``symbio solve``. Run in a subprocess (it imports ``opensim``)::

    python -m symbio.opensim.static_opt MODEL.osim MOTION.mot OUTDIR [--physiology]
        [--loads LOADS.xml] [--actuators FORCESET.xml] [--tolerance TOL] [--lowpass HZ]

Activation exponent 2 and convergence tolerance 1e-9 (the default 1e-4 gives errors of
several percent, ../shared/DESIGN.md). Writes OUTDIR/so_StaticOptimization_force.sto
(actuator forces [N]) and OUTDIR/so_StaticOptimization_activation.sto. With
``--physiology``, ``use_muscle_physiology`` is on: a muscle's force is then
a·F₀·f_L·f_V (measured with OpenSim 4.6: SO leaves out the passive fibre force and the
pennation's cos α, whatever the muscle's own settings; activations bounded by each
muscle's min/max control). ``--loads``: an ExternalLoads file; ``--actuators``: a force
set appended to the model's (the reserve and residual actuators of OpenSim's pipelines).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def static_optimization(
    osim_file: str, motion: str, outdir: str, exponent: float = 2.0, tolerance: float = 1e-9,
    physiology: bool = False, loads: str | None = None, actuators: str | None = None,
    lowpass: float = -1.0,
) -> float:
    """Run the AnalyzeTool; return its wall time [s]."""
    import opensim as osim

    from symbio.opensim.export import no_log_file

    no_log_file()
    table = osim.Storage(motion)
    t0, t1 = table.getFirstTime(), table.getLastTime()
    so = osim.StaticOptimization()
    so.setStartTime(t0)
    so.setEndTime(t1)
    so.setUseModelForceSet(True)
    so.setActivationExponent(exponent)
    so.setConvergenceCriterion(tolerance)
    so.setMaxIterations(1000)
    so.setUseMusclePhysiology(bool(physiology))
    tool = osim.AnalyzeTool()
    tool.setName("so")
    tool.setModelFilename(str(Path(osim_file).resolve()))
    tool.setCoordinatesFileName(str(Path(motion).resolve()))
    tool.setLowpassCutoffFrequency(lowpass)
    if loads:
        tool.setExternalLoadsFileName(str(Path(loads).resolve()))
    if actuators:
        files = osim.ArrayStr()
        files.append(str(Path(actuators).resolve()))
        tool.setForceSetFiles(files)
        tool.setReplaceForceSet(False)
    tool.setInitialTime(t0)
    tool.setFinalTime(t1)
    tool.setResultsDir(str(Path(outdir).resolve()))
    tool.getAnalysisSet().cloneAndAppend(so)
    # a tool read from a setup file loads its model and the states from the coordinates
    setup = Path(outdir) / "so_setup.xml"
    Path(outdir).mkdir(parents=True, exist_ok=True)
    tool.printToXML(str(setup))
    start = time.perf_counter()
    osim.AnalyzeTool(str(setup)).run()
    return time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m symbio.opensim.static_opt",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("model")
    ap.add_argument("motion")
    ap.add_argument("outdir")
    ap.add_argument("--physiology", action="store_true")
    ap.add_argument("--loads")
    ap.add_argument("--actuators")
    ap.add_argument("--tolerance", type=float, default=1e-9)
    ap.add_argument("--lowpass", type=float, default=-1.0,
                    help="OpenSim's low-pass of the coordinates [Hz] (default -1: none)")
    a = ap.parse_args(sys.argv[1:] if argv is None else argv)
    elapsed = static_optimization(a.model, a.motion, a.outdir, tolerance=a.tolerance,
                                  physiology=a.physiology, loads=a.loads,
                                  actuators=a.actuators, lowpass=a.lowpass)
    print(f"static optimization: {elapsed:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
