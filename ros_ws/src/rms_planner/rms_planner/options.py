"""Options of one offline planning run and their validation.

:func:`validate_options` checks every field in a fixed order and raises one
:class:`~rms_planner.errors.OptionsError` naming the field and the value, before any
problem is built or any solver runs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np
from numpy.typing import NDArray

from rms_planner import JOINT_NAMES, KUKA_PERIOD_S
from rms_planner.errors import OptionsError, PerceptionError

if TYPE_CHECKING:
    from rms_planner.perception import PerceptionSet
    from rms_planner.reference import MotionReference
    from rms_planner.robot import RobotModel

SOLVERS: tuple[str, ...] = ("auto", "riccati", "ipopt", "fatrop")
"""NLP solvers the planner can use: ``riccati`` (:mod:`rms_planner.ocp.ipm`, this
package's stage-structured interior point), IPOPT and FATROP (both ship with the casadi
wheel), or ``auto``: ``riccati`` for the full discretisation, IPOPT for the B-spline (and
where no C compiler is found: :func:`resolved_solver`)."""

STAGE_SOLVERS: tuple[str, ...] = ("riccati", "fatrop")
"""Solvers that need the stage structure of the full discretisation."""

DISCRETISATIONS: tuple[str, ...] = ("full", "bspline")
"""Discretisations of the joint accelerations."""

WARM_STARTS: tuple[str, ...] = ("zero", "online", "supplied")
"""Initial guesses of the solver."""

COST_FUNCTIONS: tuple[str, ...] = ("thesis", "vestibular")
"""What the optimiser minimises (:mod:`rms_planner.cost`)."""

RATE_BOUNDS: tuple[str, ...] = ("thesis", "perception")
"""The T_lower rate bound: the thesis's 3 deg/s on the norm, or per head axis."""

TUNED_WEIGHT_MIN = 0.01
"""Lower bound of alpha and beta when they are decision variables (upper bound 1)."""

POSITION_TOLERANCE = 1e-9
"""How far (rad or m) a fixed start pose may lie outside the joint limits."""

Trajectory = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
"""Joint positions, velocities, accelerations, each (N, 7) in JOINT_NAMES order."""

WarmStartProvider = Callable[["MotionReference", "RobotModel"], Trajectory]
"""Produces an initial trajectory (q, qd, qdd) for a reference, e.g. the online planner."""


@dataclass(frozen=True)
class PlannerOptions:
    """Options of one offline planning run (mirrors ``rms_msgs/PlannerOptions``).

    Attributes:
        alpha: magnitude weight of the specific force, (0, 1); the start value when
            ``tune_alpha_beta``.
        beta: magnitude weight of the angular velocity, (0, 1); start value when tuned.
        gamma: specific force (gamma) vs angular velocity (1 - gamma) weight, (0, 1).
        tune_alpha_beta: make alpha, beta decision variables in [0.01, 1] with the
            extra cost (1/alpha - 1) + (1/beta - 1) (thesis eq. 5.3).
        optimise_start: make the start configuration a decision variable within the
            joint limits (``start_configuration`` is then the initial guess).
        start_configuration: 7 values (rad, rail m) in JOINT_NAMES order, or None for
            the robot's default start pose.
        discretisation: ``"full"`` (one acceleration per 12 ms sample) or ``"bspline"``.
        bspline_knots: k, the number of B-spline "Stützstellen" per axis; the spline has
            k + 2 coefficients per axis, 7 (k + 2) variables (thesis §5.1.1).
        bspline_refine: after solving with k, solve again with 2k + 1 warm-started from
            that optimum (thesis §5.6).
        solver: ``"auto"`` (default: ``"riccati"`` for the full discretisation,
            ``"ipopt"`` for the B-spline or without a C compiler), ``"riccati"``,
            ``"ipopt"`` or ``"fatrop"``.
            ``riccati`` and FATROP need the stage structure of the full discretisation.
            ``riccati`` is IPOPT's algorithm with the Newton step solved by a Riccati
            recursion (:mod:`rms_planner.ocp.ipm`); it reaches IPOPT's optimum in a
            fraction of the time (overtaking 10 m/s, full, bounded jerk: about 1 s against
            3.8 s; see ``bench``). IPOPT stays the reference and the B-spline's solver.
        max_iterations: iteration limit of the solver (per solve).
        max_time_s: wall-clock limit of a solve, s, or None. IPOPT honours it
            (``max_wall_time``); FATROP has no time limit, so it is refused with FATROP.
        tolerance: convergence tolerance (optimality and constraint violation).
        objective_scale: the objective is multiplied by this inside the solver (IPOPT's
            ``obj_scaling_factor``; ``riccati`` likewise; not FATROP). The thesis cost
            is small (1e-5 .. 1e-3), so at the default 1 the tolerance stops the solve
            well before the optimum; 1e3 converges further (overtaking: cost 2.7e-5 at 1,
            8.5e-6 at 1e3, in 3x the iterations).
        warm_start: ``"zero"`` (standing at the start pose), ``"online"`` (the online
            planner's solution) or ``"supplied"`` (``warm_start_trajectory``).
        warm_start_trajectory: (q, qd, qdd), each (N, 7), for ``"supplied"``.
        warm_start_provider: overrides the online planner for ``"online"`` (a callable
            ``(reference, robot) -> (q, qd, qdd)``); None imports
            ``rms_planner.online.plan_online`` when needed.
        cost: ``"thesis"`` (eq. 3.18 with the lifted direction terms) or
            ``"vestibular"`` (perceived error per head axis over its threshold, through
            the vestibular model of ``perception_set``; alpha, beta do not enter it, so
            it is refused with ``tune_alpha_beta``).
        rate_bound: ``"thesis"`` (``|omega_P| <= 3 deg/s`` on T_lower) or
            ``"perception"`` (``|omega_P,i| <= threshold_i`` per head axis on T_lower,
            thresholds of ``perception_set``).
        perception_set: name of the vestibular parameter set in
            ``config/perception.yaml``, or None for the file's default. Used by the
            vestibular cost, the per-axis rate bound and the fidelity metrics of every
            plan.
        delay_window_s: the largest delay the fidelity metrics look for, s; the reference
            must be longer.
        jerk_limit: plan with bounded jerk (default): the acceleration is a state,
            linear between samples, the jerk within ``qddd_max`` of ``config/limits.yaml``
            and the plan starts and ends at rest with zero acceleration. False plans the
            thesis's held accelerations (steps at every sample, for comparison: its jerk
            breaks the limits, so it is reported with jerk violations and not played).
    """

    alpha: float = 0.3
    beta: float = 0.3
    gamma: float = 0.8
    tune_alpha_beta: bool = False
    optimise_start: bool = False
    start_configuration: tuple[float, ...] | None = None
    discretisation: Literal["full", "bspline"] = "full"
    bspline_knots: int = 21
    bspline_refine: bool = False
    solver: str = "auto"
    max_iterations: int = 500
    max_time_s: float | None = None
    tolerance: float = 1e-6
    objective_scale: float = 1.0
    warm_start: Literal["zero", "online", "supplied"] = "zero"
    warm_start_trajectory: Trajectory | None = None
    warm_start_provider: WarmStartProvider | None = None
    cost: Literal["thesis", "vestibular"] = "thesis"
    rate_bound: Literal["thesis", "perception"] = "thesis"
    perception_set: str | None = None
    delay_window_s: float = 1.0
    jerk_limit: bool = True


def _weight(name: str, value: object) -> None:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        msg = f"{name}: weight must be a number, got {value!r}"
        raise OptionsError(msg) from None
    if not (math.isfinite(v) and 0.0 < v < 1.0):
        msg = f"{name}: weight must be strictly inside (0, 1), got {v}"
        raise OptionsError(msg)


def resolved_solver(options: PlannerOptions) -> str:
    """The solver a plan runs: ``options.solver``, with ``auto`` resolved.

    ``auto`` is ``riccati`` for the full discretisation when a C compiler is on PATH
    (its recursion is compiled on first use), else ``ipopt``; a plan reports the solver
    that ran (``PlanResult.solver``).
    """
    if options.solver != "auto":
        return str(options.solver)
    from rms_planner.ocp.stage import c_compiler  # noqa: PLC0415

    return "riccati" if options.discretisation == "full" and c_compiler() else "ipopt"


def validate_options(
    options: PlannerOptions, robot: RobotModel, *, n_samples: int | None = None
) -> None:
    """Check planner options against the robot, one error per rule, in a fixed order.

    Order: alpha, beta, gamma, discretisation, bspline_knots, solver (and its fit with
    the discretisation), max_iterations, max_time_s, tolerance, objective_scale (and its
    fit with the solver), start_configuration
    (length, finite, within limits), warm_start, warm_start_trajectory, cost (and its
    fit with tune_alpha_beta), jerk_limit, rate_bound, perception_set (a known set), delay_window_s
    (positive, shorter than the reference).

    Args:
        options: the options.
        robot: the robot model (joint limits, default start pose).
        n_samples: the reference length; when given, a supplied warm-start trajectory
            must have exactly this many samples and the reference must be longer than
            the delay window.

    Raises:
        OptionsError: naming the first invalid field and its value.
    """
    _weight("alpha", options.alpha)
    _weight("beta", options.beta)
    _weight("gamma", options.gamma)
    if options.discretisation not in DISCRETISATIONS:
        msg = (
            f"discretisation: unknown discretisation {options.discretisation!r}; "
            f"expected one of {DISCRETISATIONS}"
        )
        raise OptionsError(msg)
    knots = options.bspline_knots
    if isinstance(knots, bool) or not isinstance(knots, int | np.integer) or knots < 1:
        msg = f"bspline_knots: need an integer >= 1, got {knots!r}"
        raise OptionsError(msg)
    if options.solver not in SOLVERS:
        msg = f"solver: unknown solver {options.solver!r}; expected one of {SOLVERS}"
        raise OptionsError(msg)
    if options.solver in STAGE_SOLVERS and options.discretisation == "bspline":
        msg = (
            f"solver: {options.solver!r} needs the stage-wise structure of the full "
            "discretisation; use solver='ipopt' (or 'auto') with discretisation='bspline'"
        )
        raise OptionsError(msg)
    iters = options.max_iterations
    if isinstance(iters, bool) or not isinstance(iters, int | np.integer) or iters < 1:
        msg = f"max_iterations: need an integer >= 1, got {iters!r}"
        raise OptionsError(msg)
    if options.max_time_s is not None:
        t = float(options.max_time_s)
        if not (math.isfinite(t) and t > 0.0):
            msg = f"max_time_s: need a positive number of seconds or None, got {t}"
            raise OptionsError(msg)
        if options.solver == "fatrop":
            msg = (
                "max_time_s: FATROP (through CasADi) has no wall-time limit; use "
                "solver='ipopt' or limit max_iterations instead"
            )
            raise OptionsError(msg)
    tol = float(options.tolerance)
    if not (math.isfinite(tol) and 0.0 < tol < 1.0):
        msg = f"tolerance: need a value in (0, 1), got {tol}"
        raise OptionsError(msg)
    scale = float(options.objective_scale)
    if not (math.isfinite(scale) and scale > 0.0):
        msg = f"objective_scale: need a positive finite factor, got {scale}"
        raise OptionsError(msg)
    if scale != 1.0 and options.solver == "fatrop":
        msg = (
            "objective_scale: FATROP (through CasADi) has no objective scaling; use "
            "solver='riccati' or 'ipopt'"
        )
        raise OptionsError(msg)
    start_configuration(options, robot)
    if options.warm_start not in WARM_STARTS:
        msg = f"warm_start: unknown warm start {options.warm_start!r}; expected {WARM_STARTS}"
        raise OptionsError(msg)
    if options.warm_start == "supplied":
        if options.warm_start_trajectory is None:
            msg = "warm_start_trajectory: required when warm_start='supplied'"
            raise OptionsError(msg)
        check_trajectory(options.warm_start_trajectory, n_samples, "warm_start_trajectory")
    if options.cost not in COST_FUNCTIONS:
        msg = f"cost: unknown cost {options.cost!r}; expected one of {COST_FUNCTIONS}"
        raise OptionsError(msg)
    if options.cost == "vestibular" and options.tune_alpha_beta:
        msg = (
            "cost: 'vestibular' has no alpha, beta (they weigh the thesis cost's magnitude "
            "terms); set tune_alpha_beta to false"
        )
        raise OptionsError(msg)
    if not isinstance(options.jerk_limit, bool | np.bool_):
        msg = f"jerk_limit: need true or false, got {options.jerk_limit!r}"
        raise OptionsError(msg)
    if options.rate_bound not in RATE_BOUNDS:
        msg = f"rate_bound: unknown rate bound {options.rate_bound!r}; expected {RATE_BOUNDS}"
        raise OptionsError(msg)
    perception_parameters(options)
    window = options.delay_window_s
    try:
        window = float(window)
    except (TypeError, ValueError):
        msg = f"delay_window_s: need a number of seconds, got {options.delay_window_s!r}"
        raise OptionsError(msg) from None
    if not (math.isfinite(window) and window > 0.0):
        msg = f"delay_window_s: need a positive number of seconds, got {window}"
        raise OptionsError(msg)
    if n_samples is not None:
        from rms_planner.perception import check_delay_window  # noqa: PLC0415

        try:
            check_delay_window(n_samples, KUKA_PERIOD_S, window)
        except PerceptionError as exc:
            raise OptionsError(str(exc)) from None


def perception_parameters(options: PlannerOptions) -> PerceptionSet:
    """The vestibular parameter set the options name (None: the file's default).

    Raises:
        OptionsError: naming ``perception_set``: unknown name (listing the known ones),
            or the set or its file is invalid.
    """
    from rms_planner.perception import perception_set  # noqa: PLC0415

    try:
        return perception_set(options.perception_set)
    except PerceptionError as exc:
        msg = f"perception_set: {exc}"
        raise OptionsError(msg) from None


def start_configuration(options: PlannerOptions, robot: RobotModel) -> NDArray[np.float64]:
    """The start pose to use: the option's, or the robot's default; checked.

    Args:
        options: the options.
        robot: the robot model.

    Returns:
        (7,) start configuration in JOINT_NAMES order.

    Raises:
        OptionsError: wrong length, non-finite, or outside the joint limits.
    """
    if options.start_configuration is None:
        q0 = np.asarray(robot.q_start, dtype=np.float64)
    else:
        try:
            q0 = np.asarray(options.start_configuration, dtype=np.float64).reshape(-1)
        except (TypeError, ValueError):
            msg = f"start_configuration: not numeric: {options.start_configuration!r}"
            raise OptionsError(msg) from None
    n = len(JOINT_NAMES)
    if q0.shape != (n,):
        msg = f"start_configuration: need {n} values ({', '.join(JOINT_NAMES)}), got {q0.size}"
        raise OptionsError(msg)
    if not np.isfinite(q0).all():
        msg = f"start_configuration: non-finite value in {q0.tolist()}"
        raise OptionsError(msg)
    q_min = np.asarray(robot.q_min, dtype=np.float64)
    q_max = np.asarray(robot.q_max, dtype=np.float64)
    bad = np.flatnonzero((q0 < q_min - POSITION_TOLERANCE) | (q0 > q_max + POSITION_TOLERANCE))
    if bad.size:
        i = int(bad[0])
        msg = (
            f"start_configuration: {JOINT_NAMES[i]} = {q0[i]} is outside its limits "
            f"[{q_min[i]}, {q_max[i]}]"
        )
        raise OptionsError(msg)
    return np.clip(q0, q_min, q_max)


def check_trajectory(trajectory: object, n_samples: int | None, field: str) -> Trajectory:
    """Check a (q, qd, qdd) trajectory: three finite (N, 7) arrays of equal length.

    Args:
        trajectory: the candidate.
        n_samples: required N, or None for any N >= 2.
        field: the option's name for error messages.

    Returns:
        The three arrays as float64.

    Raises:
        OptionsError: naming the field, the part (q, qd, qdd) and the problem.
    """
    if not isinstance(trajectory, tuple | list) or len(trajectory) != 3:
        msg = f"{field}: need a tuple (q, qd, qdd) of three arrays"
        raise OptionsError(msg)
    out = []
    for part, value in zip(("q", "qd", "qdd"), trajectory, strict=True):
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            msg = f"{field}.{part}: not numeric"
            raise OptionsError(msg) from None
        if arr.ndim != 2 or arr.shape[1] != len(JOINT_NAMES):
            msg = f"{field}.{part}: expected shape (N, {len(JOINT_NAMES)}), got {arr.shape}"
            raise OptionsError(msg)
        if n_samples is not None and arr.shape[0] != n_samples:
            msg = f"{field}.{part}: expected {n_samples} samples, got {arr.shape[0]}"
            raise OptionsError(msg)
        bad = np.flatnonzero(~np.isfinite(arr).all(axis=1))
        if bad.size:
            msg = f"{field}.{part}: non-finite value at sample {int(bad[0])}"
            raise OptionsError(msg)
        out.append(arr)
    return out[0], out[1], out[2]


__all__ = [
    "COST_FUNCTIONS",
    "DISCRETISATIONS",
    "RATE_BOUNDS",
    "SOLVERS",
    "STAGE_SOLVERS",
    "TUNED_WEIGHT_MIN",
    "WARM_STARTS",
    "PlannerOptions",
    "Trajectory",
    "WarmStartProvider",
    "check_trajectory",
    "perception_parameters",
    "resolved_solver",
    "start_configuration",
    "validate_options",
]
