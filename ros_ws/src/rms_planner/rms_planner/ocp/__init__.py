"""The optimal-control problem of the offline planner: discretisations and solvers.

* :mod:`~rms_planner.ocp.stage`: one-stage cost and rate functions, compiled.
* :mod:`~rms_planner.ocp.full`: the full (12 ms) discretisation, stage-structured.
* :mod:`~rms_planner.ocp.bspline`: the B-spline basis of the accelerations.
* :mod:`~rms_planner.ocp.solve`: IPOPT / FATROP runs, status, progress.
"""

from __future__ import annotations

from rms_planner.ocp.bspline import basis_matrix, project
from rms_planner.ocp.full import build_full
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.solve import ProgressInfo, SolveOutcome, solve_nlp
from rms_planner.ocp.stage import StageLibrary, stage_library

__all__ = [
    "JointLimits",
    "Nlp",
    "ProgressInfo",
    "SolveOutcome",
    "StageLibrary",
    "basis_matrix",
    "build_full",
    "project",
    "solve_nlp",
    "stage_library",
]
