"""Validation of planner options: one check per option, in a fixed order.

:data:`VALIDATORS` holds the check of each option of
:class:`~rms_planner.offline.options.PlannerOptions` (whose fields declare the rest: type,
default, documentation); :func:`validate_options` runs them in their order and raises one
:class:`~rms_planner.errors.OptionsError` naming the field and the value, before any
problem is built or any solver runs. :func:`start_configuration`,
:func:`check_trajectory` and :func:`perception_parameters` check and resolve the values
the planner uses (the start pose, a warm-start trajectory, the vestibular parameter set).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray
from rms_common.constants import JOINT_NAMES, KUKA_PERIOD_S

from rms_planner.errors import OptionsError, PerceptionError
from rms_planner.ocp.problem import Trajectory
from rms_planner.offline.horizon import (
    check_planning,
    check_receding_step,
    check_receding_window,
)
from rms_planner.offline.options import (
    COST_FUNCTIONS,
    DISCRETISATIONS,
    INERTIA_SCALINGS,
    RATE_BOUNDS,
    SOLVERS,
    STAGE_SOLVERS,
    WARM_STARTS,
    PlannerOptions,
    resolved_solver,
)

if TYPE_CHECKING:
    from rms_planner.perception import PerceptionSet
    from rms_planner.robot.model import RobotModel

POSITION_TOLERANCE = 1e-9
"""How far (rad or m) a fixed start pose may lie outside the joint limits."""

Check = Callable[[PlannerOptions, "RobotModel", "int | None"], None]
"""The check of one option: ``(options, robot, n_samples)``; raises OptionsError."""


def _weight(name: str) -> Check:
    def check(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
        value = getattr(options, name)
        try:
            v = float(value)
        except (TypeError, ValueError):
            msg = f"{name}: weight must be a number, got {value!r}"
            raise OptionsError(msg) from None
        if not (math.isfinite(v) and 0.0 < v < 1.0):
            msg = f"{name}: weight must be strictly inside (0, 1), got {v}"
            raise OptionsError(msg)

    return check


def _count(name: str) -> Check:
    def check(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
        value = getattr(options, name)
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
            msg = f"{name}: need an integer >= 1, got {value!r}"
            raise OptionsError(msg)

    return check


def _check_discretisation(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.discretisation not in DISCRETISATIONS:
        msg = (
            f"discretisation: unknown discretisation {options.discretisation!r}; "
            f"expected one of {DISCRETISATIONS}"
        )
        raise OptionsError(msg)


def _check_solver(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.solver not in SOLVERS:
        msg = f"solver: unknown solver {options.solver!r}; expected one of {SOLVERS}"
        raise OptionsError(msg)
    if options.solver in STAGE_SOLVERS and options.discretisation == "bspline":
        msg = (
            f"solver: {options.solver!r} needs the stage-wise structure of the full "
            "discretisation; use solver='ipopt' (or 'auto') with discretisation='bspline'"
        )
        raise OptionsError(msg)


def _check_max_time(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.max_time_s is None:
        return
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


def _check_tolerance(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    tol = float(options.tolerance)
    if not (math.isfinite(tol) and 0.0 < tol < 1.0):
        msg = f"tolerance: need a value in (0, 1), got {tol}"
        raise OptionsError(msg)


def _check_optimality_gap(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.optimality_gap is None:
        return
    gap = float(options.optimality_gap)
    if not (math.isfinite(gap) and 0.0 <= gap <= 1.0):
        msg = f"optimality_gap: need a share in [0, 1] or None, got {gap}"
        raise OptionsError(msg)
    if gap > 0.0 and options.solver == "fatrop":
        msg = (
            "optimality_gap: FATROP (through CasADi) has no objective scaling to act on the "
            "certificate; use solver='riccati' or 'ipopt', or optimality_gap=0"
        )
        raise OptionsError(msg)


def _check_objective_scale(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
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


def _check_inertia_scaling(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.inertia_scaling not in INERTIA_SCALINGS:
        msg = (
            f"inertia_scaling: unknown scaling {options.inertia_scaling!r}; expected "
            f"{INERTIA_SCALINGS}"
        )
        raise OptionsError(msg)
    solver = resolved_solver(options)
    if options.inertia_scaling != "identity" and solver != "riccati":
        msg = (
            f"inertia_scaling: {options.inertia_scaling!r} is riccati's inertia correction; "
            f"{solver} has its own (delta_w I); use solver='riccati' or "
            "inertia_scaling='identity'"
        )
        raise OptionsError(msg)


def _check_start(options: PlannerOptions, robot: RobotModel, _n: int | None) -> None:
    start_configuration(options, robot)


def _check_warm_start(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.warm_start not in WARM_STARTS:
        msg = f"warm_start: unknown warm start {options.warm_start!r}; expected {WARM_STARTS}"
        raise OptionsError(msg)


def _check_warm_trajectory(options: PlannerOptions, _robot: RobotModel, n: int | None) -> None:
    if options.warm_start != "supplied":
        return
    if options.warm_start_trajectory is None:
        msg = "warm_start_trajectory: required when warm_start='supplied'"
        raise OptionsError(msg)
    check_trajectory(options.warm_start_trajectory, n, "warm_start_trajectory")


def _check_cost(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.cost not in COST_FUNCTIONS:
        msg = f"cost: unknown cost {options.cost!r}; expected one of {COST_FUNCTIONS}"
        raise OptionsError(msg)
    if options.cost == "vestibular" and options.tune_alpha_beta:
        msg = (
            "cost: 'vestibular' has no alpha, beta (they weigh the thesis cost's magnitude "
            "terms); set tune_alpha_beta to false"
        )
        raise OptionsError(msg)


def _check_jerk_limit(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if not isinstance(options.jerk_limit, bool | np.bool_):
        msg = f"jerk_limit: need true or false, got {options.jerk_limit!r}"
        raise OptionsError(msg)


def _check_rate_bound(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    if options.rate_bound not in RATE_BOUNDS:
        msg = f"rate_bound: unknown rate bound {options.rate_bound!r}; expected {RATE_BOUNDS}"
        raise OptionsError(msg)


def _check_perception_set(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    perception_parameters(options)


def _check_delay_window(options: PlannerOptions, _robot: RobotModel, n: int | None) -> None:
    try:
        window = float(options.delay_window_s)
    except (TypeError, ValueError):
        msg = f"delay_window_s: need a number of seconds, got {options.delay_window_s!r}"
        raise OptionsError(msg) from None
    if not (math.isfinite(window) and window > 0.0):
        msg = f"delay_window_s: need a positive number of seconds, got {window}"
        raise OptionsError(msg)
    if n is not None:
        from rms_planner.perception import check_delay_window  # noqa: PLC0415  (scipy: heavy)

        try:
            check_delay_window(n, KUKA_PERIOD_S, window)
        except PerceptionError as exc:
            raise OptionsError(str(exc)) from None


VALIDATORS: Mapping[str, Check] = MappingProxyType(
    {
        "alpha": _weight("alpha"),
        "beta": _weight("beta"),
        "gamma": _weight("gamma"),
        "discretisation": _check_discretisation,
        "bspline_knots": _count("bspline_knots"),
        "solver": _check_solver,
        "max_iterations": _count("max_iterations"),
        "max_time_s": _check_max_time,
        "tolerance": _check_tolerance,
        "objective_scale": _check_objective_scale,
        "optimality_gap": _check_optimality_gap,
        "inertia_scaling": _check_inertia_scaling,
        "start_configuration": _check_start,
        "warm_start": _check_warm_start,
        "warm_start_trajectory": _check_warm_trajectory,
        "cost": _check_cost,
        "jerk_limit": _check_jerk_limit,
        "rate_bound": _check_rate_bound,
        "perception_set": _check_perception_set,
        "delay_window_s": _check_delay_window,
        "planning": check_planning,
        "receding_window_s": check_receding_window,
        "receding_step_s": check_receding_step,
    }
)
"""The check of each option, in the order :func:`validate_options` runs them; a check
also tests the option's fit with others (solver with discretisation, max_time_s and
objective_scale, optimality_gap and inertia_scaling with solver, cost with tune_alpha_beta).
tune_alpha_beta,
optimise_start, bspline_refine and warm_start_provider need none."""


def validate_options(
    options: PlannerOptions, robot: RobotModel, *, n_samples: int | None = None
) -> None:
    """Check planner options against the robot, one error per rule, in a fixed order.

    The order is that of :data:`VALIDATORS`: alpha, beta, gamma, discretisation,
    bspline_knots, solver (and its fit with the discretisation), max_iterations,
    max_time_s, tolerance, objective_scale, optimality_gap, inertia_scaling (each and its
    fit with the solver),
    start_configuration (length, finite, within limits), warm_start,
    warm_start_trajectory, cost (and its fit with tune_alpha_beta), jerk_limit,
    rate_bound, perception_set (a known set), delay_window_s (positive, shorter than the
    reference), planning (and its fit with the others), receding_window_s (not shorter
    than the time to stop), receding_step_s (not longer than the window).

    Args:
        options: the options.
        robot: the robot model (joint limits, default start pose).
        n_samples: the reference length; when given, a supplied warm-start trajectory
            must have exactly this many samples and the reference must be longer than
            the delay window.

    Raises:
        OptionsError: naming the first invalid field and its value.
    """
    for check in VALIDATORS.values():
        check(options, robot, n_samples)


def perception_parameters(options: PlannerOptions) -> PerceptionSet:
    """The vestibular parameter set the options name (None: the file's default).

    Raises:
        OptionsError: naming ``perception_set``: unknown name (listing the known ones),
            or the set or its file is invalid.
    """
    from rms_planner.perception import perception_set  # noqa: PLC0415  (scipy: heavy)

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
    "POSITION_TOLERANCE",
    "VALIDATORS",
    "Check",
    "check_trajectory",
    "perception_parameters",
    "start_configuration",
    "validate_options",
]
