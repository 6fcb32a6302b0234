"""The offline planner: reference in, verified joint trajectory out.

``plan`` validates everything first (reference, options against the robot, the memory
the solve needs) and only then builds and solves the optimal-control problem of
:mod:`rms_planner.ocp`. After the solve the published trajectory is re-integrated from
its accelerations (:func:`integrate`: linear between samples with bounded jerk, held
without; so it is consistent to rounding), and it is judged by
:func:`rms_planner.judge.evaluate.evaluate_trajectory`, code independent of the
optimiser (numeric Pinocchio for the perceived motion, numpy for both costs, the perception
metrics, the limits up to the jerk and the rate bound), as every other trajectory the
project reports.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray
from rms_common.constants import JOINT_NAMES

from rms_planner.errors import MotionReferenceError, OptionsError
from rms_planner.judge.evaluate import CostWeights, evaluate_trajectory
from rms_planner.ocp.bspline import basis_matrix
from rms_planner.ocp.full import ProblemData, build_full, with_data
from rms_planner.ocp.full_layout import FilterDynamics
from rms_planner.ocp.outcome import ProgressInfo, SolveOutcome
from rms_planner.ocp.problem import JointLimits, Nlp, Trajectory
from rms_planner.ocp.solve import clear_solver_cache, solve_nlp
from rms_planner.ocp.stage import StageLayout, StageLibrary, VestibularCostSpec, stage_library
from rms_planner.offline.horizon import samples
from rms_planner.offline.memory import check_memory
from rms_planner.offline.options import PlannerOptions, resolved_solver
from rms_planner.offline.receding import RecedingSettings, run_receding, window_model
from rms_planner.offline.result import PlanResult
from rms_planner.offline.stages import stage_layout
from rms_planner.offline.validation import (
    check_trajectory,
    perception_parameters,
    start_configuration,
    validate_options,
)
from rms_planner.perception import DiscreteModel, PerceptionSet, discretise, perceive
from rms_planner.reference.model import MotionReference
from rms_planner.reference.preprocess import PreparedReference, prepare_reference
from rms_planner.reference.thresholds import OMEGA_THRESHOLD_RAD_S
from rms_planner.robot.kinematics import head_motion_function
from rms_planner.robot.model import RobotModel, load_robot

_LIBRARIES: dict[tuple[object, ...], tuple[object, StageLibrary]] = {}


def _library(
    robot: RobotModel, layout: StageLayout, vestibular: VestibularCostSpec | None
) -> StageLibrary:
    """The (compiled, cached) stage library of a robot model, layout and cost."""
    key = (id(robot), layout, None if vestibular is None else vestibular.key())
    hit = _LIBRARIES.get(key)
    if hit is not None and hit[0] is robot:
        return hit[1]
    lib = stage_library(head_motion_function(robot), layout=layout, vestibular=vestibular)
    _LIBRARIES[key] = (robot, lib)
    return lib


@dataclass(frozen=True)
class _Perception:
    """The perception model of one plan: parameters, discretisation, perceived reference."""

    parameters: PerceptionSet
    model: DiscreteModel
    perceived_reference: NDArray[np.float64]


def _perception(options: PlannerOptions, prep: PreparedReference) -> _Perception:
    pset = perception_parameters(options)
    model = discretise(pset, prep.dt_s)
    perceived = perceive(pset, prep.specific_force_head, prep.angular_velocity_head, prep.dt_s)
    return _Perception(pset, model, perceived)


def clear_caches() -> None:
    """Forget cached NLP structures and solvers (the compiled stage library stays on disk).

    The benchmark calls this before every run so that its setup times are those of a
    first plan.
    """
    _STRUCTURES.clear()
    clear_solver_cache()


def integrate(
    q0: NDArray[np.float64], qdd: NDArray[np.float64], dt_s: float, *, linear: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Positions and velocities from rest at ``q0`` under the sampled accelerations.

    Held accelerations (``linear=False``): ``q[k+1] = q[k] + dt qd[k] + dt^2/2 qdd[k]``,
    ``qd[k+1] = qd[k] + dt qdd[k]``. Linear between samples (bounded jerk):
    ``q[k+1] = q[k] + dt qd[k] + dt^2 (2 qdd[k] + qdd[k+1]) / 6``,
    ``qd[k+1] = qd[k] + dt (qdd[k] + qdd[k+1]) / 2``. Both with ``qd[0] = 0``.

    Args:
        q0: (7,) start pose.
        qdd: (N, 7) accelerations.
        dt_s: period, s.
        linear: the acceleration is linear between samples (else held).

    Returns:
        (q, qd), each (N, 7).
    """
    a0, a1 = qdd[:-1], qdd[1:]
    dv = 0.5 * (a0 + a1) if linear else a0
    dq = (2.0 * a0 + a1) / 6.0 if linear else 0.5 * a0
    qd = np.zeros_like(qdd)
    qd[1:] = np.cumsum(dv * dt_s, axis=0)
    q = np.empty_like(qdd)
    q[0] = q0
    q[1:] = q0 + np.cumsum(qd[:-1] * dt_s + dt_s * dt_s * dq, axis=0)
    return q, qd


def _warm_start(
    reference: MotionReference,
    robot: RobotModel,
    options: PlannerOptions,
    q0: NDArray[np.float64],
) -> Trajectory:
    n = reference.n_samples
    if options.warm_start == "zero":
        return np.tile(q0, (n, 1)), np.zeros((n, 7)), np.zeros((n, 7))
    if options.warm_start == "supplied":
        return check_trajectory(options.warm_start_trajectory, n, "warm_start_trajectory")
    out: object
    if options.warm_start_provider is None:
        try:
            from rms_planner.online import plan_online  # noqa: PLC0415  (pinocchio: heavy)
        except ImportError as exc:
            msg = f"warm_start: 'online' needs rms_planner.online.plan_online ({exc})"
            raise OptionsError(msg) from exc
        out = plan_online(reference, robot)
    else:
        out = options.warm_start_provider(reference, robot)
    if hasattr(out, "q") and hasattr(out, "qd") and hasattr(out, "qdd"):
        out = (out.q, out.qd, out.qdd)
    return check_trajectory(out, n, "warm_start (online)")


_STRUCTURES: dict[tuple[object, ...], tuple[object, Nlp]] = {}
_MAX_CACHED_STRUCTURES = 8


def _problem_data(
    prep: PreparedReference,
    perception: _Perception,
    options: PlannerOptions,
    q0: NDArray[np.float64],
) -> ProblemData:
    return ProblemData(
        prep=prep,
        alpha=options.alpha,
        beta=options.beta,
        gamma=options.gamma,
        q_start=q0,
        perceived_reference=(
            perception.perceived_reference if options.cost == "vestibular" else None
        ),
        rate_bounds=(
            perception.parameters.thresholds[3:] if options.rate_bound == "perception" else None
        ),
    )


def _build(
    data: ProblemData,
    robot: RobotModel,
    library: StageLibrary,
    *,
    options: PlannerOptions,
    perception: _Perception,
    knots: int | None,
) -> Nlp:
    """The NLP of a reference, reusing a cached structure of the same shape.

    The structure depends on N, the discretisation, the flags, the perception model and
    the robot's limits only; the reference, the weights, the rate bounds and a fixed
    start pose are data (:func:`rms_planner.ocp.full.with_data`), so planning a second
    reference of the same length (or the same one with other weights) rebuilds nothing
    and reuses the solver.
    """
    prep = data.prep
    vestibular = library.layout.n_filter > 0
    dynamics = (
        FilterDynamics.from_model(perception.model.a, perception.model.b) if vestibular else None
    )
    key = (
        id(robot),
        id(library),
        prep.n_samples,
        options.optimise_start,
        knots,
        None if dynamics is None else (dynamics.a.tobytes(), dynamics.b.tobytes()),
    )
    hit = _STRUCTURES.get(key)
    if hit is not None and hit[0] is robot:
        return with_data(hit[1], data)
    basis = None
    label = "full"
    if knots is not None:
        basis = basis_matrix(knots, prep.n_samples, prep.dt_s)
        label = f"bspline_k{knots}"
    nlp = build_full(
        data,
        JointLimits.from_robot(robot),
        library,
        optimise_start=options.optimise_start,
        control_basis=basis,
        label=label,
        filter_dynamics=dynamics,
    )
    _STRUCTURES[key] = (robot, nlp)
    while len(_STRUCTURES) > _MAX_CACHED_STRUCTURES:
        _STRUCTURES.pop(next(iter(_STRUCTURES)))
    return nlp


@dataclass(frozen=True)
class PlanningProblem:
    """A planning problem built and ready to solve (everything :func:`plan` sets up).

    Attributes:
        reference: the motion reference.
        prep: its preprocessed form (head frame, filtered rates, T_higher).
        robot: the robot model.
        options: the validated options (a warm start's first sample as the start pose
            when no start pose was given).
        perception: the perception model of the plan.
        library: the compiled stage functions.
        nlp: the NLP (cached structure with this problem's data).
        initial_guess: the warm-start trajectory (q, qd, qdd), each (N, 7).
        knots: the B-spline's k, or None for the full discretisation.
        setup_time_s: wall time of the set-up, s.
    """

    reference: MotionReference
    prep: PreparedReference
    robot: RobotModel
    options: PlannerOptions
    perception: _Perception
    library: StageLibrary
    nlp: Nlp
    initial_guess: Trajectory
    knots: int | None
    setup_time_s: float

    @property
    def q_start(self) -> NDArray[np.float64]:
        """The (fixed, or initial-guess when free) start pose."""
        return np.asarray(self.initial_guess[0][0], dtype=np.float64)


class _SetUp(NamedTuple):
    """The validated request, prepared (:func:`_set_up`); ``started``: the set-up's start."""

    robot: RobotModel
    q_start: NDArray[np.float64]
    started: float
    prep: PreparedReference
    perception: _Perception
    layout: StageLayout
    vestibular: VestibularCostSpec | None


def _set_up(
    reference: MotionReference, options: PlannerOptions, robot: RobotModel | None
) -> _SetUp:
    """Check the request (raising as :func:`plan`), prepare the reference and perception."""
    if not isinstance(reference, MotionReference):
        msg = f"reference: expected a MotionReference, got {type(reference).__name__}"
        raise MotionReferenceError(msg)
    if not isinstance(options, PlannerOptions):
        msg = f"options: expected PlannerOptions, got {type(options).__name__}"
        raise OptionsError(msg)
    robot = load_robot() if robot is None else robot
    validate_options(options, robot, n_samples=reference.n_samples)
    q_start = start_configuration(options, robot)
    started = time.perf_counter()
    prep = prepare_reference(reference)
    perception = _perception(options, prep)
    layout, vestibular = stage_layout(options, perception.parameters, perception.model)
    return _SetUp(robot, q_start, started, prep, perception, layout, vestibular)


def build_problem(
    reference: MotionReference,
    options: PlannerOptions = PlannerOptions(),  # noqa: B008
    *,
    robot: RobotModel | None = None,
) -> PlanningProblem:
    """Validate a request and build its NLP (the set-up part of :func:`plan`).

    Args:
        reference: the motion reference.
        options: planner options (validated against the robot first).
        robot: the robot model; None loads the configured one.

    Returns:
        The problem, ready for :func:`rms_planner.ocp.solve.solve_nlp`.

    Raises:
        MotionReferenceError, OptionsError: as :func:`plan`.
    """
    robot, q_start, t_setup, prep, perception, layout, vestibular = _set_up(
        reference, options, robot
    )
    knots = options.bspline_knots if options.discretisation == "bspline" else None
    n = reference.n_samples
    most_knots = 0 if knots is None else (2 * knots + 1 if options.bspline_refine else knots)
    n_coefficients = 0 if knots is None else len(JOINT_NAMES) * (most_knots + 2)
    check_memory((n - 1) * layout.nz + layout.nx + n_coefficients, n_samples=n)
    warm = _warm_start(reference, robot, options, q_start)
    if options.warm_start != "zero" and options.start_configuration is None:
        # No start pose was asked for: start where the warm-start trajectory starts (the
        # online planner's fixed start pose), so the initial guess is feasible.
        first = dataclasses.replace(options, start_configuration=tuple(warm[0][0]))
        try:
            q_start = start_configuration(first, robot)
        except OptionsError as exc:
            msg = f"warm_start: the warm-start trajectory's first sample: {exc}"
            raise OptionsError(msg) from None
        options = first
    library = _library(robot, layout, vestibular)
    data = _problem_data(prep, perception, options, q_start)
    nlp = _build(data, robot, library, options=options, perception=perception, knots=knots)
    return PlanningProblem(
        reference=reference,
        prep=prep,
        robot=robot,
        options=options,
        perception=perception,
        library=library,
        nlp=nlp,
        initial_guess=warm,
        knots=knots,
        setup_time_s=time.perf_counter() - t_setup,
    )


def _solve(
    nlp: Nlp,
    x0: NDArray[np.float64],
    options: PlannerOptions,
    *,
    progress: Callable[[ProgressInfo], None] | None,
    warm: bool,
) -> SolveOutcome:
    """``nlp`` solved from ``x0`` with the options' solver, limits and settings."""
    return solve_nlp(
        nlp,
        resolved_solver(options),
        x0,
        max_iterations=options.max_iterations,
        tolerance=options.tolerance,
        max_time_s=options.max_time_s,
        progress=progress,
        warm=warm,
        objective_scale=options.objective_scale,
        optimality_gap=options.optimality_gap,
        inertia_scaling=options.inertia_scaling,
    )


def plan(
    reference: MotionReference,
    options: PlannerOptions = PlannerOptions(),  # noqa: B008
    *,
    robot: RobotModel | None = None,
    progress: Callable[[ProgressInfo], None] | None = None,
) -> PlanResult:
    """Plan the joint trajectory that best renders a motion reference.

    Args:
        reference: the motion reference (validated: 12 ms, N >= 2, finite).
        options: planner options (validated against the robot before anything runs).
        robot: the robot model; None loads the configured one.
        progress: called with solver progress (riccati, IPOPT: every iteration; FATROP:
            per iteration from its log).

    Returns:
        The plan. A solve that did not converge is returned with ``success=False``, its
        last iterate and the solver's status; it is never reported as a success.

    Raises:
        MotionReferenceError: ``reference`` is not a MotionReference.
        OptionsError: an option is invalid (names the field), or the reference is too long
            for the memory available (:func:`rms_planner.offline.memory.check_memory`, checked
            before anything large is allocated).
        SolverError: the solver could not be created or run.
    """
    if isinstance(options, PlannerOptions) and options.planning == "receding":
        return _plan_receding(reference, options, robot=robot, progress=progress)
    problem = build_problem(reference, options, robot=robot)
    robot, prep, perception, nlp = problem.robot, problem.prep, problem.perception, problem.nlp
    knots, warm, library = problem.knots, problem.initial_guess, problem.library
    setup_time = problem.setup_time_s
    x0 = nlp.pack(warm, options.alpha, options.beta)
    outcome = _solve(nlp, x0, options, progress=progress, warm=options.warm_start != "zero")
    solves = [outcome]
    if knots is not None and options.bspline_refine:
        (q_c, qd_c, qdd_c), a_c, b_c = nlp.unpack(outcome.x)
        if not options.tune_alpha_beta:
            a_c, b_c = options.alpha, options.beta
        t_setup = time.perf_counter()
        fine_options = dataclasses.replace(options, alpha=a_c, beta=b_c)
        fine_data = _problem_data(prep, perception, fine_options, q_c[0])
        nlp = _build(
            fine_data,
            robot,
            library,
            options=fine_options,
            perception=perception,
            knots=2 * knots + 1,
        )
        setup_time += time.perf_counter() - t_setup
        x0 = nlp.pack((q_c, qd_c, qdd_c), a_c, b_c)
        outcome = _solve(nlp, x0, options, progress=progress, warm=True)
        solves.append(outcome)
    return evaluate_plan(  # the solves' times, iterations and progress summed
        *(reference, prep, robot, nlp, outcome),
        options=options,
        perception=perception,
        solve_time_s=sum(o.solve_time_s for o in solves),
        setup_time_s=setup_time + sum(o.setup_time_s for o in solves),
        evaluation_time_s=sum(o.evaluation_time_s for o in solves),
        iterations=sum(o.iterations for o in solves),
        history=[info for o in solves for info in o.history],
    )


def _plan_receding(
    reference: MotionReference,
    options: PlannerOptions,
    *,
    robot: RobotModel | None,
    progress: Callable[[ProgressInfo], None] | None,
) -> PlanResult:
    """``planning: receding``: the ride window by window (:mod:`rms_planner.offline.receding`)."""
    robot, q_start, t_setup, prep, perception, layout, vestibular = _set_up(
        reference, options, robot
    )
    w = min(samples(options.receding_window_s, prep.dt_s) + 1, reference.n_samples)
    check_memory((w - 1) * layout.nz + layout.nx, n_samples=w)
    library = _library(robot, layout, vestibular)
    model = window_model(options, library, JointLimits.from_robot(robot), perception.parameters)
    setup = time.perf_counter() - t_setup
    run = run_receding(
        prep,
        q_start,
        model,
        RecedingSettings(options.receding_window_s, options.receding_step_s),
        perceived_reference=None if vestibular is None else perception.perceived_reference,
        progress=progress,
    )
    nlp, outcome = run.as_solve(f"receding_{options.receding_window_s:g}s")
    return evaluate_plan(
        *(reference, prep, robot, nlp, outcome),
        options=options,
        perception=perception,
        solve_time_s=outcome.solve_time_s,
        setup_time_s=setup + outcome.setup_time_s,
        iterations=outcome.iterations,
        history=outcome.history,
    )


def evaluate_plan(
    reference: MotionReference,
    prep: PreparedReference,
    robot: RobotModel,
    nlp: Nlp,
    outcome: SolveOutcome,
    *,
    options: PlannerOptions,
    perception: _Perception,
    solve_time_s: float,
    setup_time_s: float,
    iterations: int,
    evaluation_time_s: float = 0.0,
    history: list[ProgressInfo],
) -> PlanResult:
    """Turn a solver outcome into a :class:`PlanResult`, judged independently.

    The published trajectory starts and ends at rest (the last acceleration, and with a
    jerk limit the first, set to 0) and is re-integrated from the solver's accelerations
    (:func:`integrate`); :func:`rms_planner.judge.evaluate.evaluate_trajectory` judges it
    (rest required, the rate bound of ``options.rate_bound`` checked).
    """
    (q_sol, qd_sol, qdd), alpha, beta = nlp.unpack(outcome.x)
    if not options.tune_alpha_beta:
        alpha, beta = options.alpha, options.beta
    q0 = np.asarray(q_sol[0], dtype=np.float64)
    qdd = np.asarray(qdd, dtype=np.float64)
    qdd[-1] = 0.0
    if options.jerk_limit:
        qdd[0] = 0.0  # at rest (a_0 = 0 holds to the solver's tolerance)
    q, qd = integrate(q0, qdd, prep.dt_s, linear=options.jerk_limit)
    drift = max(float(np.max(np.abs(q - q_sol))), float(np.max(np.abs(qd - qd_sol))))
    bounds = (
        perception.parameters.thresholds[3:]
        if options.rate_bound == "perception"
        else np.array([OMEGA_THRESHOLD_RAD_S])
    )
    weights = CostWeights(
        alpha=min(max(alpha, 1e-9), 1.0),
        beta=min(max(beta, 1e-9), 1.0),
        gamma=options.gamma,
        tuned=options.tune_alpha_beta,
    )
    judged = evaluate_trajectory(
        robot,
        prep,
        q,
        qd,
        qdd,
        weights,
        perception=perception.parameters,
        delay_window_s=options.delay_window_s,
        cost_function=options.cost,
        acceleration_profile="linear" if options.jerk_limit else "hold",
        require_rest=True,
        rate_bounds=bounds,
    )
    motion = judged.motion
    f_p, w_p = judged.specific_force, judged.angular_velocity
    for arr in (q, qd, qdd, f_p, w_p):
        arr.setflags(write=False)
    return PlanResult(
        success=bool(outcome.success and judged.violations == 0),
        solver_success=bool(outcome.success),
        status=outcome.status,
        iterations=int(iterations),
        solve_time_s=float(solve_time_s),
        setup_time_s=float(setup_time_s),
        evaluation_time_s=float(evaluation_time_s),
        t_s=prep.t_s,
        q=q,
        qd=qd,
        qdd=qdd,
        specific_force_head=f_p,
        angular_velocity_head=w_p,
        reference_specific_force=np.asarray(prep.specific_force_head),
        reference_angular_velocity_filtered=np.asarray(prep.angular_velocity_filtered),
        higher=np.asarray(prep.higher),
        cost=motion.cost,
        terms={**motion.terms, "total": motion.cost},
        objective=float(outcome.objective),
        standstill_cost=motion.standstill_cost,
        alpha=float(alpha),
        beta=float(beta),
        gamma=float(options.gamma),
        q0=q0,
        n_variables=int(nlp.n_free),
        n_nlp_variables=int(nlp.n_variables),
        discretisation=nlp.label,
        solver=resolved_solver(options),
        verification=judged.verification,
        rms_specific_force=judged.rms_specific_force,
        rms_angular_velocity=judged.rms_angular_velocity,
        progress=history,
        reference_name=reference.name,
        solver_drift=drift,
        cost_function=options.cost,
        thesis_cost=motion.thesis_cost,
        thesis_terms=motion.thesis_terms,
        vestibular_cost=motion.vestibular_cost,
        vestibular_terms=motion.vestibular_terms,
        perception=motion.fidelity,
        rate_bound=judged.rate_bound,
    )


__all__ = [
    "PlanningProblem",
    "build_problem",
    "clear_caches",
    "evaluate_plan",
    "integrate",
    "plan",
]
