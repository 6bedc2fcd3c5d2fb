"""The walking trial end to end (issue 16): OpenSim's planar gait model and subject01's
recorded trial, through symbio, beside OpenSim — a figure and a short report.

Model and data: gait10dof18musc scaled to subject01 and its walking trial, by Ajay Seth
(after Delp et al. 1990, Yamaguchi and Zajac 1989, Anderson and Pandy 1999, 2001), from
OpenSim's public model repository, CC BY 3.0 (tests/data/gait10dof18musc/README.md).

Steps, all with OpenSim's own choices so that the comparisons are like with like:

1. ``symbio import-osim subject01.osim --loads subject01_walk_grf.xml`` (needs OpenSim;
   or ``--model FILE.toml`` to use an imported model);
2. inverse dynamics (``symbio id``): 6 Hz OpenSim low-pass (walk_Setup_ID.xml), quintic
   splines, the ground reactions; compared with OpenSim's published subject01_walk_ID.sto;
3. static optimization (``symbio solve``): stress cost p = 2 with ideal muscles and
   OpenSim's reserves (weight 1: the objective is OpenSim's Σa² + ΣR²), joint reactions;
4. OpenSim's StaticOptimization on the same trial (tolerance 1e-4, its reserve actuator
   file), when OpenSim is importable.

Writes OUT/gait_trial.png (muscle forces of the right leg beside OpenSim's, residuals and
reserves, joint reactions at hip, knee and ankle) and OUT/gait_trial.md (the numbers).

    python examples/python/gait_trial.py [-o OUT] [--model subject01.toml]
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "gait10dof18musc"
OSIM, IK, GRF = (DATA / "subject01.osim", DATA / "subject01_walk_IK.mot",
                 DATA / "subject01_walk_grf.xml")
RESERVES = DATA / "gait10dof_Reserve_Actuators.xml"
CREDIT = ("Model and data: gait10dof18musc / subject01 by Ajay Seth after Delp et al. (1990), "
          "OpenSim model repository, CC BY 3.0.")
#: right stance: the right vertical ground reaction above this [N] (a stated threshold)
STANCE_N = 20.0


def read_table(path: Path) -> tuple[list[str], np.ndarray]:
    """Labels and rows of an OpenSim .sto/.mot."""
    lines = path.read_text().splitlines()
    k = next(i for i, s in enumerate(lines) if s.strip().lower() == "endheader")
    names = lines[k + 1].split()
    return names, np.array([[float(v) for v in s.split()] for s in lines[k + 2:] if s.strip()])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default="gait_trial", help="output folder")
    ap.add_argument("--model", help="an imported subject01 model (default: import it)")
    args = ap.parse_args(argv)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    have_opensim = importlib.util.find_spec("opensim") is not None
    toml = Path(args.model) if args.model else out / "subject01.toml"
    if not args.model:
        if not have_opensim:
            print("importing subject01.osim needs OpenSim; give --model", file=sys.stderr)
            return 2
        subprocess.run([sys.executable, "-m", "symbio.cli", "import-osim", str(OSIM), "-o",
                        str(toml), "--loads", str(GRF)], check=True, capture_output=True)

    from symbio.dynamics import inverse_dynamics
    from symbio.model import load_model
    from symbio.motion import load_motion
    from symbio.motion.formats.external_loads import read_external_loads
    from symbio.solve import solve_motion

    model = load_model(toml)
    traj = load_motion(model, IK, spline="quintic", resample=1, output="samples",
                       lowpass=6.0, filter="opensim")
    loads, _ = read_external_loads(GRF, model, traj.t)
    traj = traj.with_loads(loads)
    t = np.asarray(traj.t)
    body_weight = sum(s.mass for s in model.segments) * model.gravity

    # inverse dynamics against OpenSim's published result (on its own output times)
    id_names, id_data = read_table(DATA / "subject01_walk_ID.sto")
    on_theirs = load_motion(model, IK, spline="quintic", resample=1, output=id_data[:, 0],
                            lowpass=6.0, filter="opensim")
    on_theirs = on_theirs.with_loads(read_external_loads(GRF, model, on_theirs.t)[0])
    id_cols = inverse_dynamics(model, on_theirs).columns()
    id_rel = {c: float(np.max(np.abs(v - id_data[:, id_names.index(c)]))
                       / np.max(np.abs(id_data[:, id_names.index(c)])))
              for c, v in id_cols.items()}

    # static optimization with OpenSim's reserves
    sol = solve_motion(model, traj, coords="joint_angles", reserve=1.0)
    forces = {mu.name: sol.force[:, i] for i, mu in enumerate(model.muscles)}
    theirs = None
    if have_opensim:
        subprocess.run([sys.executable, "-m", "symbio.opensim.static_opt", str(OSIM), str(IK),
                        str(out / "opensim_so"), "--loads", str(GRF), "--actuators",
                        str(RESERVES), "--tolerance", "1e-4", "--lowpass", "6"],
                       check=True, capture_output=True)
        so_names, so_data = read_table(out / "opensim_so" / "so_StaticOptimization_force.sto")
        theirs = {n: so_data[:, so_names.index(n)] for n in so_names[1:]}
    stance = loads[:, 1] > STANCE_N  # the right load's F_y

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    right = [mu.name for mu in model.muscles if mu.name.endswith("_r")]
    fig = plt.figure(figsize=(13, 10), layout="constrained")
    grid = fig.add_gridspec(4, 4)
    for k, name in enumerate(right):
        ax = fig.add_subplot(grid[k // 4, k % 4])
        ax.fill_between(t, 0, 1, where=stance, transform=ax.get_xaxis_transform(),
                        color="0.92", lw=0)
        ax.plot(t, forces[name], color="C0", lw=1.6, label="symbio")
        if theirs is not None:
            ax.plot(t, theirs[name], color="C1", lw=1.0, ls="--", label="OpenSim SO")
        ax.set_title(name, fontsize=9)
        ax.set_ylabel("F [N]", fontsize=8)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=7)
    ax = fig.add_subplot(grid[2, 1:3])
    for i, n in enumerate(sol.coordinate_names):
        if np.max(np.abs(sol.reserve[:, i])) > 1.0:
            ax.plot(t, sol.reserve[:, i], label=f"reserve {n} [N m]")
    base = sol.reactions[model.joint("ground_pelvis").name] if "ground_pelvis" in \
        {j.name for j in model.joints} else None
    if base is not None:
        ax.plot(t, base[:, 0], label="residual F_x (pelvis_tx) [N]")
        ax.plot(t, base[:, 1], label="residual F_y (pelvis_ty) [N]")
    ax.set_title("residuals and reserves", fontsize=9)
    ax.legend(fontsize=7)
    ax.tick_params(labelsize=7)
    ax = fig.add_subplot(grid[3, :])
    for j in ("hip_r", "knee_r", "ankle_r"):
        ax.plot(t, np.hypot(*sol.reactions[j].T) / body_weight, label=f"|R| {j}")
    ax.fill_between(t, 0, 1, where=stance, transform=ax.get_xaxis_transform(), color="0.92",
                    lw=0)
    ax.set_xlabel("time [s] (grey: right stance, F_y > 20 N)")
    ax.set_ylabel("body weights")
    ax.set_title("joint reactions (force on the distal segment)", fontsize=9)
    ax.legend(fontsize=7)
    fig.suptitle("subject01 walking: static optimization, p = 2, ideal muscles, OpenSim's "
                 f"reserves\n{CREDIT}", fontsize=9)
    png = out / "gait_trial.png"
    from symbio.atomic import replacing_file, write_text

    with replacing_file(png, "wb") as fh:  # a temporary sibling, renamed into place
        fig.savefig(fh, dpi=110, format="png")

    lines = [
        "# subject01 walking trial through symbio", "",
        CREDIT, "",
        f"{len(t)} frames, {t[0]:g}–{t[-1]:g} s; 6 Hz OpenSim low-pass, quintic splines, "
        "ground reactions by natural cubic splines (as OpenSim's tools).", "",
        "## Inverse dynamics against OpenSim's published subject01_walk_ID.sto", "",
        "| coordinate | max difference / peak |", "|---|---|",
        *[f"| {c} | {v:.2e} |" for c, v in id_rel.items()], "",
        "## Static optimization (p = 2, ideal muscles, OpenSim's reserves)", "",
        f"frames optimal: {int(np.sum(sol.status == 'optimal'))} of {len(t)}", "",
        "| muscle | peak force [N] | max difference from OpenSim SO [N] |", "|---|---|---|",
    ]
    for name, f in forces.items():
        d = "" if theirs is None else f"{np.max(np.abs(f - theirs[name])):.3g}"
        lines.append(f"| {name} | {np.max(f):.1f} | {d} |")
    lines += ["", "| joint | peak reaction [body weights] |", "|---|---|"]
    for j in ("hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"):
        lines.append(f"| {j} | {np.max(np.hypot(*sol.reactions[j].T)) / body_weight:.2f} |")
    lines += ["", "| reserve | peak [N m] |", "|---|---|"]
    for i, n in enumerate(sol.coordinate_names):
        lines.append(f"| {n} | {np.max(np.abs(sol.reserve[:, i])):.3g} |")
    if theirs is None:
        lines += ["", "OpenSim is not importable here: no OpenSim SO columns."]
    else:
        lines += ["", "OpenSim's StaticOptimization converges on every frame only at "
                  "tolerance 1e-4; its forces then differ from the exact optimum by up to "
                  "~14 N (issue 16), which bounds the differences above."]
    lines += ["", "![the trial](gait_trial.png)", ""]
    write_text(out / "gait_trial.md", "\n".join(lines))
    print(f"wrote {png} and {out / 'gait_trial.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
