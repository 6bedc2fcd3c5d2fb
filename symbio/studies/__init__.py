"""Sensitivity studies (stage 7): the source paper's four comparisons (seed 004 §6, Figs.
9–13) and Monte Carlo over the runtime parameters.

A study is data (:mod:`symbio.studies.base`): the model variants it compares (chains of
model operations), its runs, what it measures, and the criteria that turn the numbers into
verdicts (:mod:`symbio.studies.criteria`, every threshold in one table). Each returns a
:class:`StudyResult`; :func:`write_report` writes CSVs, figures and report.md, and
:func:`reproduce` runs the four comparisons on every synthetic task of the model.
"""

from symbio.studies.base import Measurements, Run, Study, StudyResult
from symbio.studies.coordinates import CoordinatesStudy, coordinates_study
from symbio.studies.costs import CostsStudy, costs_study
from symbio.studies.criteria import THRESHOLDS, Conclusion, Criterion
from symbio.studies.decomposition import DecompositionStudy, decomposition_study
from symbio.studies.montecarlo import Perturbation, montecarlo_study
from symbio.studies.motion import motion_figure
from symbio.studies.paths import PathsStudy, paths_study
from symbio.studies.report import (
    TaskReport,
    oi_variant_path,
    reproduce,
    run_studies,
    write_report,
)

__all__ = [
    "THRESHOLDS",
    "Conclusion",
    "CoordinatesStudy",
    "CostsStudy",
    "Criterion",
    "DecompositionStudy",
    "Measurements",
    "PathsStudy",
    "Perturbation",
    "Run",
    "Study",
    "StudyResult",
    "TaskReport",
    "coordinates_study",
    "costs_study",
    "decomposition_study",
    "montecarlo_study",
    "motion_figure",
    "oi_variant_path",
    "paths_study",
    "reproduce",
    "run_studies",
    "write_report",
]
