"""The solver ``riccati`` as :func:`rms_planner.ocp.solve.solve_nlp` runs it.

IPOPT's interior-point algorithm (:mod:`~rms_planner.ocp.solvers.riccati.ipm`) with the
Newton step solved stage by stage (a Riccati recursion in C), on the same derivative
functions IPOPT gets. Its stage structure (:class:`~rms_planner.ocp.solvers.riccati.
structure.StageStructure`, index maps and evaluation buffers) is built once per NLP
structure (:func:`stage_structure`; the cache is :mod:`rms_planner.ocp.solve`'s);
numpy's BLAS is held to one thread during the solve (its small dense blocks ran 4x
slower with a second, spinning thread).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray
from threadpoolctl import threadpool_limits

from rms_planner.errors import SolverError
from rms_planner.ocp.outcome import WARM_START_IPOPT, ProgressInfo, SolveOutcome
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati import clib as riccati_c
from rms_planner.ocp.solvers.riccati.ipm import IpmSettings, solve_ipm
from rms_planner.ocp.solvers.riccati.structure import StageStructure


def require_stage_structure(nlp: Nlp) -> tuple[int, int]:
    """The stage sizes (nx, nz) of ``nlp``.

    Raises:
        SolverError: the NLP is not stage-structured (the B-spline discretisation).
    """
    if nlp.stage_sizes is None or not nlp.stage_structure:
        msg = (
            "solver: 'riccati' needs the stage structure of the full discretisation; "
            f"{nlp.label} has none"
        )
        raise SolverError(msg)
    return nlp.stage_sizes


def stage_structure(nlp: Nlp) -> StageStructure:
    """Compile (or load) the Riccati library, then read the stage structure of ``nlp``.

    Raises:
        SolverError: no C compiler, or the NLP does not have the structure.
    """
    sizes = require_stage_structure(nlp)
    riccati_c.library()  # compiled (or loaded from the cache) before the solve
    return StageStructure(nlp, *sizes)


def solve_riccati(
    nlp: Nlp,
    structure: StageStructure,
    x0: NDArray[np.float64],
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None,
    progress: Callable[[ProgressInfo], None] | None,
    warm: bool,
    objective_scale: float,
    optimality_gap: float,
    setup_started: float,
    inertia_scaling: str = "identity",
) -> SolveOutcome:
    """Solve ``nlp`` with ``riccati``; the arguments are those of ``solve_nlp``.

    Args:
        nlp: the problem (stage-structured, with parameter values).
        structure: its stage structure (:func:`stage_structure`).
        x0: initial guess.
        max_iterations: iteration limit.
        tolerance: convergence tolerance.
        max_time_s: wall-time limit, or None.
        progress: called per iteration.
        warm: start with IPOPT's warm-start ``mu_init`` and ``bound_push``.
        objective_scale: factor on the objective inside the solver at the start.
        optimality_gap: the certificate's bound on the barrier's share of the objective
            (0: none; :class:`~rms_planner.ocp.solvers.riccati.ipm.IpmSettings`).
        setup_started: ``time.perf_counter()`` when the setup began.
        inertia_scaling: ``"identity"`` or ``"curvature"`` (:class:`IpmSettings`).

    Returns:
        The outcome with the last iterate.

    Raises:
        SolverError: the step could not be computed.
    """
    settings = IpmSettings(
        tol=float(tolerance),
        max_iterations=int(max_iterations),
        max_time_s=max_time_s,
        mu_init=float(WARM_START_IPOPT["mu_init"]) if warm else 0.1,
        bound_push=float(WARM_START_IPOPT["bound_push"]) if warm else 1e-2,
        objective_scale=float(objective_scale),
        optimality_gap=float(optimality_gap),
        inertia_scaling=inertia_scaling,
    )
    setup = time.perf_counter() - setup_started
    with threadpool_limits(limits=1, user_api="blas"):
        return solve_ipm(nlp, structure, x0, settings, progress=progress, setup_time_s=setup)


__all__ = ["require_stage_structure", "solve_riccati", "stage_structure"]
