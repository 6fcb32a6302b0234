"""Running the planner's solvers on an :class:`~rms_planner.ocp.problem.Nlp`: the dispatch.

:func:`solve_nlp` hands the problem to one of three solvers:

* **riccati** (:mod:`rms_planner.ocp.solvers.riccati.solver`): IPOPT's interior-point
  algorithm with the Newton step solved stage by stage (a Riccati recursion in C);
* **IPOPT** and **FATROP** through CasADi's ``nlpsol``
  (:mod:`rms_planner.ocp.solvers.casadi`).

What a solver builds for an NLP structure (the CasADi solver object, or riccati's stage
structure with its index maps and buffers) is cached here and reused for NLPs of the
same structure (same N, flags, robot: the same ``hess_lag`` function), so that planning
again with another reference only sets new data. The outcome types are
:mod:`rms_planner.ocp.outcome`'s, and so is the certificate of convergence
(``optimality_gap``, :data:`~rms_planner.ocp.outcome.DEFAULT_OPTIMALITY_GAP`): riccati
rescales the objective during its solve, IPOPT is restarted warm here (:func:`_ipopt`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass, replace
from typing import TypeVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.outcome import (
    DEFAULT_OPTIMALITY_GAP,
    ProgressInfo,
    SolveOutcome,
    rescale_factor,
    with_unmet,
)
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers import casadi as casadi_solvers
from rms_planner.ocp.solvers.riccati import solver as riccati
from rms_planner.ocp.solvers.riccati.structure import StageStructure

_K = TypeVar("_K", bound=Hashable)
_V = TypeVar("_V")

_CasadiSolver = tuple[ca.Function, casadi_solvers.IterationCallback | None]

_SOLVERS: dict[tuple[object, ...], tuple[ca.Function, _CasadiSolver]] = {}
_STAGE_STRUCTURES: dict[int, tuple[ca.Function, StageStructure]] = {}
_MAX_CACHED_SOLVERS = 8
"""Solvers are reused for NLPs of the same structure (same N, flags, robot)."""


def clear_solver_cache() -> None:
    """Forget the cached solver objects."""
    _SOLVERS.clear()
    _STAGE_STRUCTURES.clear()


def _cached(
    cache: dict[_K, tuple[ca.Function, _V]],
    key: _K,
    owner: ca.Function,
    build: Callable[[], _V],
) -> _V:
    """The cached value of ``key``, built if missing or made for another structure.

    ``owner`` (the NLP's ``hess_lag``) is kept with the value: a key that holds an
    ``id`` is only a hit while the object it was taken from is the same one. The
    oldest entries are dropped beyond :data:`_MAX_CACHED_SOLVERS`.
    """
    hit = cache.get(key)
    if hit is not None and hit[0] is owner:
        return hit[1]
    value = build()
    cache[key] = (owner, value)
    while len(cache) > _MAX_CACHED_SOLVERS:
        cache.pop(next(iter(cache)))
    return value


def solve_nlp(
    nlp: Nlp,
    solver: str,
    x0: NDArray[np.float64],
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None = None,
    progress: Callable[[ProgressInfo], None] | None = None,
    warm: bool = False,
    objective_scale: float = 1.0,
    optimality_gap: float | None = None,
    inertia_scaling: str = "identity",
) -> SolveOutcome:
    """Solve the NLP from ``x0`` with the stage-structured interior point, IPOPT or FATROP.

    Args:
        nlp: the problem.
        solver: ``"riccati"``, ``"ipopt"`` or ``"fatrop"``.
        x0: initial guess (clipped into the variable bounds).
        max_iterations: iteration limit.
        tolerance: convergence tolerance.
        max_time_s: wall-time limit (riccati, IPOPT), or None.
        progress: called per iteration (riccati, IPOPT: callback; FATROP: parsed from
            its log).
        warm: ``x0`` is a good guess (a supplied, online or coarser solution): start
            with a small barrier parameter.
        objective_scale: factor on the objective inside the solver at the start (not
            FATROP).
        optimality_gap: the certificate's bound on the barrier's share of the objective
            (:data:`~rms_planner.ocp.outcome.DEFAULT_OPTIMALITY_GAP` if None; FATROP
            none): riccati rescales during the solve, IPOPT restarts warm (:func:`_ipopt`).
        inertia_scaling: riccati's inertia correction, ``"identity"`` (IPOPT's) or
            ``"curvature"`` (:class:`~rms_planner.ocp.solvers.riccati.ipm.IpmSettings`).

    Returns:
        The outcome with the last iterate.

    Raises:
        SolverError: unknown solver, an inertia scaling other than riccati's
            ``"identity"`` for another solver, or the solver could not be created or run.
    """
    t0 = time.perf_counter()
    if inertia_scaling != "identity" and solver != "riccati":
        msg = f"solver: inertia_scaling {inertia_scaling!r} is riccati's, not {solver}'s"
        raise SolverError(msg)
    gap = (
        (0.0 if solver == "fatrop" else DEFAULT_OPTIMALITY_GAP)
        if optimality_gap is None
        else float(optimality_gap)
    )
    if solver == "riccati":
        riccati.require_stage_structure(nlp)
        structure = _cached(
            _STAGE_STRUCTURES,
            id(nlp.hess_lag),
            nlp.hess_lag,
            lambda: riccati.stage_structure(nlp),
        )
        return riccati.solve_riccati(
            nlp,
            structure,
            x0,
            max_iterations=max_iterations,
            tolerance=tolerance,
            max_time_s=max_time_s,
            progress=progress,
            warm=warm,
            objective_scale=objective_scale,
            optimality_gap=gap,
            inertia_scaling=inertia_scaling,
            setup_started=t0,
        )
    casadi_solvers.single_threaded_blas()
    settings = _CasadiSettings(solver, int(max_iterations), float(tolerance), max_time_s)
    start = _Start(warm, float(objective_scale))
    outcome = _casadi(nlp, settings, x0, progress=progress, start=start, t0=t0)
    if solver == "ipopt":
        outcome = _ipopt(
            nlp, settings, outcome, progress=progress, gap=gap, start_scale=start.objective_scale
        )
    return outcome


@dataclass(frozen=True)
class _CasadiSettings:
    """What a CasADi solve keeps over its restarts: solver, limits, tolerance."""

    solver: str
    max_iterations: int
    tolerance: float
    max_time_s: float | None


@dataclass(frozen=True)
class _Start:
    """How a CasADi solve starts: warm, the objective's factor, IPOPT's ``mu_init``."""

    warm: bool
    objective_scale: float
    mu_init: float | None = None
    multipliers: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None


def _casadi(
    nlp: Nlp,
    settings: _CasadiSettings,
    x0: NDArray[np.float64],
    *,
    progress: Callable[[ProgressInfo], None] | None,
    start: _Start,
    t0: float,
) -> SolveOutcome:
    """One run of IPOPT or FATROP (the solver object cached per structure and settings)."""
    solver = settings.solver
    live_fatrop = solver == "fatrop" and progress is not None
    key = (
        id(nlp.hess_lag),
        solver,
        settings.max_iterations,
        settings.tolerance,
        settings.max_time_s,
        start.warm,
        live_fatrop,
        start.objective_scale,
        start.mu_init,
    )
    s, callback = _cached(
        _SOLVERS,
        key,
        nlp.hess_lag,
        lambda: casadi_solvers.create(
            nlp,
            solver,
            max_iterations=settings.max_iterations,
            tolerance=settings.tolerance,
            max_time_s=settings.max_time_s,
            warm=start.warm,
            verbose=live_fatrop,
            objective_scale=start.objective_scale,
            mu_init=start.mu_init,
        ),
    )
    return casadi_solvers.run(
        s,
        callback,
        nlp,
        solver,
        x0,
        progress=progress,
        live_fatrop=live_fatrop,
        setup_started=t0,
        objective_scale=start.objective_scale,
        multipliers=start.multipliers,
        tolerance=settings.tolerance,
    )


def _ipopt(
    nlp: Nlp,
    settings: _CasadiSettings,
    outcome: SolveOutcome,
    *,
    progress: Callable[[ProgressInfo], None] | None,
    gap: float,
    start_scale: float,
) -> SolveOutcome:
    """IPOPT's certificate: restart warm with a larger ``obj_scaling_factor`` while it fails.

    A converged IPOPT solve whose barrier share (:func:`.casadi.barrier_share`) is above
    ``gap`` is solved again from its primal-dual point with the objective multiplied by
    :func:`~rms_planner.ocp.outcome.rescale_factor` and ``mu_init`` the last ``mu`` in
    the new units (the same point of the central path), within the iteration and time
    limits that are left. Iterations, times and histories add up.
    """
    scale = start_scale
    while outcome.success and outcome.barrier_share is not None:
        factor = rescale_factor(outcome.barrier_share, gap, scale, start_scale)
        if factor is None or outcome.lam_x is None or outcome.lam_g is None:
            return outcome
        left = settings.max_iterations - outcome.iterations
        time_left = (
            None if settings.max_time_s is None else settings.max_time_s - outcome.solve_time_s
        )
        if left <= 0 or (time_left is not None and time_left <= 0.0):
            limit = "Maximum_Iterations_Exceeded" if left <= 0 else "Maximum_WallTime_Exceeded"
            unmet = [("barrier share of the objective", outcome.barrier_share, gap)]
            return replace(outcome, success=False, status=with_unmet(limit, unmet))
        scale *= factor
        mu_last = outcome.barrier_share * abs(outcome.objective) * scale
        mu_last /= max(1, casadi_solvers.bound_count(nlp))
        again = _casadi(
            nlp,
            replace(settings, max_iterations=left, max_time_s=time_left),
            outcome.x,
            progress=progress,
            start=_Start(True, scale, max(mu_last, 1e-11), (outcome.lam_x, outcome.lam_g)),
            t0=time.perf_counter(),
        )
        outcome = _joined(outcome, again)
    return outcome


def _joined(first: SolveOutcome, then: SolveOutcome) -> SolveOutcome:
    """The outcome of a solve and its restart: the restart's point, summed counts."""
    offset = first.iterations
    history = list(first.history) + [
        replace(h, iteration=h.iteration + offset, elapsed_s=h.elapsed_s + first.solve_time_s)
        for h in then.history
    ]
    return replace(
        then,
        iterations=first.iterations + then.iterations,
        solve_time_s=first.solve_time_s + then.setup_time_s + then.solve_time_s,
        setup_time_s=first.setup_time_s,
        history=history,
        evaluation_time_s=first.evaluation_time_s + then.evaluation_time_s,
        objective_evaluations=first.objective_evaluations + then.objective_evaluations,
    )


__all__ = ["clear_solver_cache", "solve_nlp"]
