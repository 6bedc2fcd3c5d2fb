"""Motion data: markers and angles from files (or the SYNTHETIC task standing in for the
unavailable recording of seed 004), smoothed with cubic splines as in seed 004 §4, as a
:class:`Trajectory` that every coordinate set maps to its own coordinates.

>>> from symbio.model import load_model
>>> from symbio.motion import load_motion
>>> traj = load_motion(load_model("upper_limb"), "synthetic")
>>> traj.synthetic, traj.phi.shape, traj.joint_names
(True, (360, 2), ['S', 'E'])
"""

from symbio.motion.checks import MotionWarning, check_motion
from symbio.motion.data import AngleData, MarkerData, check_time
from symbio.motion.errors import MotionError
from symbio.motion.io import (
    Table,
    angles_from_table,
    read_angles,
    read_angles_csv,
    read_c3d,
    read_csv_table,
    read_markers,
    read_markers_csv,
    read_sto,
    read_sto_table,
    read_trc,
    write_c3d,
    write_csv,
    write_markers,
    write_markers_csv,
    write_sto,
    write_trc,
)
from symbio.motion.markers import angles_from_markers, fit_rotation, segment_markers
from symbio.motion.measured import MeasuredTrajectory, SmoothedMarkers, smooth_markers
from symbio.motion.pipeline import load_motion, save_trajectory, trajectory_from_data
from symbio.motion.smoothing import (
    FRAMES_RULE,
    Rate,
    Smoothing,
    butterworth,
    parse_frames,
    smooth,
    spline_fit,
)
from symbio.motion.synthetic import (
    SEED004_PROFILES,
    SYNTHETIC_NOTE,
    joint_profiles,
    synthetic_motion,
    synthetic_task,
    synthetic_trajectory,
)
from symbio.motion.trajectory import Trajectory, trajectory_from_angles

__all__ = [
    "FRAMES_RULE",
    "Rate",
    "parse_frames",
    "SEED004_PROFILES",
    "SYNTHETIC_NOTE",
    "AngleData",
    "MarkerData",
    "MeasuredTrajectory",
    "MotionError",
    "MotionWarning",
    "SmoothedMarkers",
    "Smoothing",
    "Table",
    "Trajectory",
    "angles_from_markers",
    "angles_from_table",
    "butterworth",
    "check_motion",
    "check_time",
    "fit_rotation",
    "joint_profiles",
    "load_motion",
    "read_angles",
    "read_angles_csv",
    "read_c3d",
    "read_csv_table",
    "read_markers",
    "read_markers_csv",
    "read_sto",
    "read_sto_table",
    "read_trc",
    "save_trajectory",
    "segment_markers",
    "smooth",
    "smooth_markers",
    "spline_fit",
    "synthetic_motion",
    "synthetic_task",
    "synthetic_trajectory",
    "trajectory_from_angles",
    "trajectory_from_data",
    "write_c3d",
    "write_csv",
    "write_markers",
    "write_markers_csv",
    "write_sto",
    "write_trc",
]
