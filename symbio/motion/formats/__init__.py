"""Motion file formats, one module per format (each documents what it reads and writes):

- :mod:`~symbio.motion.formats.csv_files` — marker CSV (``time,S_x,S_y,…``) and angle CSV
  (``time,S,E[,S0_x,S0_y]``), with ``# key=value`` header lines;
- :mod:`~symbio.motion.formats.sto` — OpenSim .sto/.mot angles;
- :mod:`~symbio.motion.formats.trc` — TRC (OpenSim marker file) markers;
- :mod:`~symbio.motion.formats.c3d` — C3D markers (optional ``ezc3d``);
- :mod:`~symbio.motion.formats.angles` — angle columns resolved against a model (CSV, .sto);
- :mod:`~symbio.motion.formats._common` — shared helpers (lines, numbers, tables, units, axes).

Every reader error is a :class:`~symbio.motion.errors.MotionError` naming the file, the
column and/or line and what was expected. Reading and writing by suffix:
:mod:`symbio.motion.io`.
"""

from symbio.motion.formats._common import Axes, PathLike, Table, length_factor
from symbio.motion.formats.angles import angles_from_table
from symbio.motion.formats.c3d import read_c3d, write_c3d
from symbio.motion.formats.csv_files import (
    read_angles_csv,
    read_csv_table,
    read_markers_csv,
    write_csv,
    write_markers_csv,
)
from symbio.motion.formats.sto import read_sto, read_sto_table, write_sto
from symbio.motion.formats.trc import read_trc, write_trc

__all__ = [
    "Axes",
    "PathLike",
    "Table",
    "angles_from_table",
    "length_factor",
    "read_angles_csv",
    "read_c3d",
    "read_csv_table",
    "read_markers_csv",
    "read_sto",
    "read_sto_table",
    "read_trc",
    "write_c3d",
    "write_csv",
    "write_markers_csv",
    "write_sto",
    "write_trc",
]
