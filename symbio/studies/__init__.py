"""Sensitivity studies: the source paper's four comparisons (seed 004 §6, Figs. 9–13).

Each study returns a :class:`StudyResult` (tables written as CSV, key numbers, the paper's
conclusions beside the numbers, and its figure); :func:`write_report` writes them with a
report.md, and :func:`reproduce` runs all of them on the synthetic task.
"""

from symbio.studies._common import Conclusion, StudyResult
from symbio.studies.coordinates import coordinates_study
from symbio.studies.costs import costs_study
from symbio.studies.decomposition import decomposition_study
from symbio.studies.montecarlo import Perturbation, montecarlo_study
from symbio.studies.motion import motion_figure
from symbio.studies.paths import paths_study
from symbio.studies.report import oi_variant_path, reproduce, write_report

__all__ = [
    "Conclusion",
    "Perturbation",
    "StudyResult",
    "coordinates_study",
    "costs_study",
    "decomposition_study",
    "montecarlo_study",
    "motion_figure",
    "oi_variant_path",
    "paths_study",
    "reproduce",
    "write_report",
]
