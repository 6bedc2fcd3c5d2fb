"""Fig. 9: the motion characteristics of the (synthetic) task."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symbio.motion import Trajectory
from symbio.studies.figures import figure_axes, save_figure


def motion_figure(traj: Trajectory, path: str | Path = "fig9_motion.png") -> Path:
    """Draw the absolute angles φ, the elbow's relative angle θ and their first and second
    time derivatives (seed 004 Fig. 9) into ``path`` (PNG) and return it."""
    fig, axes = figure_axes(3, height=2.5)
    series = [
        (traj.phi, traj.theta, "angle [deg]", "angles"),
        (traj.phi_d, traj.theta_d, "angular velocity [deg/s]", "angular velocities"),
        (traj.phi_dd, traj.theta_dd, "angular acceleration [deg/s²]", "angular accelerations"),
    ]
    for ax, (phi, theta, ylabel, what) in zip(axes, series, strict=True):
        for i, seg in enumerate(traj.segment_names):
            ax.plot(traj.t, np.degrees(phi[:, i]), label=f"φ of {seg} (absolute)")
        for i, j in enumerate(traj.joint_names):
            if i == 0:
                continue  # the first relative angle is φ of the first segment
            ax.plot(traj.t, np.degrees(theta[:, i]), ls="--", label=f"θ_{j} (relative)")
        ax.set_ylabel(ylabel)
        ax.set_title(what)
        ax.legend(ncol=3, fontsize=8)
    axes[-1].set_xlabel("time t [s]")
    return save_figure(
        fig, Path(path), f"Fig. 9: motion characteristics, {len(traj.t)} frames", traj.synthetic
    )
