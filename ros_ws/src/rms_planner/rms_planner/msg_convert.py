"""Conversions between ROS messages and the planner core's types.

Imports the message classes only (no node, no executor); kept out of the core modules so
those stay importable without ROS. Every error names the message field.

* ``rms_msgs/MotionReference`` <-> :class:`rms_planner.reference.MotionReference`
* ``rms_msgs/PlannerOptions`` <-> :class:`rms_planner.options.PlannerOptions`, with the
  node's defaults for the fields whose zero / empty value means "default"
* sampled (q, qd, qdd) at 12 ms <-> ``trajectory_msgs/JointTrajectory``
* :class:`rms_planner.result.PlanResult` -> ``rms_msgs/PlanReport``, and the report's
  perception metrics back into the summary JSON's ``perception`` object
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Vector3
from numpy.typing import NDArray
from rms_msgs.msg import MotionReference as MotionReferenceMsg
from rms_msgs.msg import PerceivedMotionSeries, PlanReport
from rms_msgs.msg import PlannerOptions as PlannerOptionsMsg
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from rms_planner import JOINT_NAMES, KUKA_PERIOD_S
from rms_planner.errors import MotionReferenceError, OptionsError, TrajectoryError
from rms_planner.options import PlannerOptions
from rms_planner.perception import AXES
from rms_planner.reference import MotionReference

if TYPE_CHECKING:
    from rms_planner.perception import FidelityReport
    from rms_planner.result import PlanResult

_DISCRETISATION_CODES = {
    PlannerOptionsMsg.DISCRETISATION_FULL: "full",
    PlannerOptionsMsg.DISCRETISATION_BSPLINE: "bspline",
}
_WARM_START_CODES = {
    PlannerOptionsMsg.WARM_START_ZERO: "zero",
    PlannerOptionsMsg.WARM_START_ONLINE: "online",
    PlannerOptionsMsg.WARM_START_SUPPLIED: "supplied",
}


def stamp_to_ns(stamp: Time) -> int:
    """Return a ``builtin_interfaces/Time`` as ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Return ns as a ``builtin_interfaces/Time``."""
    ns = max(int(ns), 0)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds_to_duration(t_s: float) -> Duration:
    """Return seconds as a ``builtin_interfaces/Duration`` (rounded to ns)."""
    ns = round(t_s * 1e9)
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _vectors(values: NDArray[np.float64]) -> list[Vector3]:
    return [Vector3(x=float(x), y=float(y), z=float(z)) for x, y, z in values]


def reference_from_msg(msg: MotionReferenceMsg, *, name: str = "reference") -> MotionReference:
    """Convert a MotionReference message into the core type (validated there).

    Args:
        msg: the message.
        name: the manoeuvre's name.

    Raises:
        MotionReferenceError: naming the field (sample_period_s, specific_force,
            angular_velocity) and the sample index.
    """
    force = np.array([(v.x, v.y, v.z) for v in msg.specific_force], dtype=float).reshape(-1, 3)
    omega = np.array([(v.x, v.y, v.z) for v in msg.angular_velocity], dtype=float).reshape(-1, 3)
    try:
        return MotionReference(
            specific_force_head=force,
            angular_velocity_head=omega,
            dt_s=msg.sample_period_s,
            frame_id=msg.header.frame_id or "occupant_head",
            name=name,
            stamp_ns=stamp_to_ns(msg.header.stamp),
        )
    except MotionReferenceError as exc:
        text = str(exc).replace("specific_force_head", "specific_force")
        text = text.replace("angular_velocity_head", "angular_velocity")
        text = text.replace("dt_s:", "sample_period_s:")
        msg_text = f"reference.{text}"
        raise MotionReferenceError(msg_text) from None


def reference_to_msg(reference: MotionReference) -> MotionReferenceMsg:
    """Convert a core MotionReference into its message."""
    msg = MotionReferenceMsg()
    msg.header.stamp = ns_to_stamp(reference.stamp_ns)
    msg.header.frame_id = reference.frame_id
    msg.sample_period_s = float(reference.dt_s)
    msg.specific_force = _vectors(reference.specific_force_head)
    msg.angular_velocity = _vectors(reference.angular_velocity_head)
    return msg


# -- options ----------------------------------------------------------------------------

OPTION_PARAMETERS: dict[str, Any] = {
    "alpha": 0.3,
    "beta": 0.3,
    "gamma": 0.8,
    "tune_alpha_beta": False,
    "optimise_start": False,
    "start_configuration": [],
    "discretisation": "full",
    "bspline_knots": 21,
    "bspline_refine": False,
    "solver": "auto",
    "max_iterations": 500,
    "max_time_s": 0.0,
    "tolerance": 1e-6,
    "warm_start": "zero",
    "cost": "thesis",
    "rate_bound": "thesis",
    "perception_set": "",
    "delay_window_s": 1.0,
    "jerk_limit": True,
}
"""The planner options as node parameters (``options.<name>``), with their types' defaults.

Strings for the enumerations (``discretisation``: full | bspline, ``warm_start``: zero |
online, ``cost``: thesis | vestibular, ``rate_bound``: thesis | perception);
``start_configuration`` empty means the robot's default pose; ``max_time_s`` 0 means no
limit; ``perception_set`` empty means the default set of ``config/perception.yaml``.
``config/planner.yaml`` documents each and sets the project defaults.
"""


def options_from_parameters(values: Mapping[str, Any]) -> PlannerOptions:
    """Build core options from ``options.*`` parameter values (keys without the prefix).

    Args:
        values: parameter name (without ``options.``) to value; missing keys take
            :data:`OPTION_PARAMETERS`' value.

    Raises:
        OptionsError: naming ``options.<name>`` for a value of the wrong kind.
    """
    merged = {**OPTION_PARAMETERS, **values}
    unknown = sorted(set(values) - set(OPTION_PARAMETERS))
    if unknown:
        msg = (
            f"options.{unknown[0]}: unknown planner option (known: {', '.join(OPTION_PARAMETERS)})"
        )
        raise OptionsError(msg)
    start = merged["start_configuration"]
    try:
        start_tuple = tuple(float(v) for v in start) if start is not None and len(start) else None
    except (TypeError, ValueError):
        msg = f"options.start_configuration: not a list of numbers: {start!r}"
        raise OptionsError(msg) from None
    if merged["warm_start"] == "supplied":
        msg = "options.warm_start: 'supplied' needs a trajectory; only a request can supply one"
        raise OptionsError(msg)
    value = _ParameterReader(merged)
    max_time = value.number("max_time_s")
    return PlannerOptions(
        alpha=value.number("alpha"),
        beta=value.number("beta"),
        gamma=value.number("gamma"),
        tune_alpha_beta=value.flag("tune_alpha_beta"),
        optimise_start=value.flag("optimise_start"),
        start_configuration=start_tuple,
        discretisation=value.text("discretisation"),  # type: ignore[arg-type]
        bspline_knots=value.integer("bspline_knots"),
        bspline_refine=value.flag("bspline_refine"),
        solver=value.text("solver"),
        max_iterations=value.integer("max_iterations"),
        max_time_s=max_time if max_time > 0.0 else None,
        tolerance=value.number("tolerance"),
        warm_start=value.text("warm_start"),  # type: ignore[arg-type]
        cost=value.text("cost"),  # type: ignore[arg-type]
        rate_bound=value.text("rate_bound"),  # type: ignore[arg-type]
        perception_set=value.text("perception_set") or None,
        delay_window_s=value.number("delay_window_s"),
        jerk_limit=value.flag("jerk_limit"),
    )


class _ParameterReader:
    """Typed reads of ``options.*`` values; a wrong kind names the parameter."""

    def __init__(self, values: Mapping[str, Any]) -> None:
        self._values = values

    def _wrong(self, name: str, kind: str) -> OptionsError:
        return OptionsError(f"options.{name}: expected {kind}, got {self._values[name]!r}")

    def number(self, name: str) -> float:
        v = self._values[name]
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self._wrong(name, "a number")
        return float(v)

    def integer(self, name: str) -> int:
        v = self._values[name]
        if isinstance(v, bool) or not isinstance(v, int):
            raise self._wrong(name, "an integer")
        return int(v)

    def flag(self, name: str) -> bool:
        v = self._values[name]
        if not isinstance(v, bool):
            raise self._wrong(name, "true or false")
        return v

    def text(self, name: str) -> str:
        v = self._values[name]
        if not isinstance(v, str):
            raise self._wrong(name, "a string")
        return v


def options_to_msg(options: PlannerOptions) -> PlannerOptionsMsg:
    """Convert core options into a PlannerOptions message (every field explicit)."""
    msg = PlannerOptionsMsg()
    msg.alpha = float(options.alpha)
    msg.beta = float(options.beta)
    msg.gamma = float(options.gamma)
    msg.tune_alpha_beta = bool(options.tune_alpha_beta)
    msg.optimise_start = bool(options.optimise_start)
    msg.start_configuration = (
        [float(v) for v in options.start_configuration] if options.start_configuration else []
    )
    codes = {v: k for k, v in _DISCRETISATION_CODES.items()}
    if options.discretisation not in codes:
        msg_text = f"discretisation: unknown {options.discretisation!r}"
        raise OptionsError(msg_text)
    msg.discretisation = codes[options.discretisation]
    msg.bspline_knots = int(options.bspline_knots)
    msg.bspline_refine = bool(options.bspline_refine)
    msg.solver = str(options.solver)
    msg.max_iterations = int(options.max_iterations)
    msg.max_time_s = float(options.max_time_s or 0.0)
    msg.tolerance = float(options.tolerance)
    warm = {v: k for k, v in _WARM_START_CODES.items()}
    if options.warm_start not in warm:
        msg_text = f"warm_start: unknown {options.warm_start!r}"
        raise OptionsError(msg_text)
    msg.warm_start = warm[options.warm_start]
    msg.cost = str(options.cost)
    msg.rate_bound = str(options.rate_bound)
    msg.perception_set = options.perception_set or ""
    msg.delay_window_s = float(options.delay_window_s)
    msg.jerk_limit = bool(options.jerk_limit)
    if options.warm_start == "supplied" and options.warm_start_trajectory is not None:
        q, qd, qdd = options.warm_start_trajectory
        msg.warm_start_trajectory = trajectory_to_msg(q, qd, qdd, KUKA_PERIOD_S)
    return msg


def options_from_msg(msg: PlannerOptionsMsg, defaults: PlannerOptions) -> PlannerOptions:
    """Convert a PlannerOptions message into core options (not yet validated).

    Fields whose zero / empty value means "default" by the interface (bspline_knots,
    solver, max_iterations, tolerance, cost, rate_bound, perception_set, delay_window_s)
    take ``defaults``'; ``max_time_s`` 0 means no limit; an empty
    ``start_configuration`` means the robot's default pose.

    Args:
        msg: the request's options.
        defaults: the node's defaults (from its ``options.*`` parameters).

    Raises:
        OptionsError: naming ``options.<field>`` for an unknown enumeration value or a
            malformed warm-start trajectory.
    """
    if msg.discretisation not in _DISCRETISATION_CODES:
        text = f"options.discretisation: unknown value {msg.discretisation} (0 = full, 1 = bspline)"
        raise OptionsError(text)
    if msg.warm_start not in _WARM_START_CODES:
        text = (
            f"options.warm_start: unknown value {msg.warm_start} "
            "(0 = zero, 1 = online, 2 = supplied)"
        )
        raise OptionsError(text)
    warm_start = _WARM_START_CODES[msg.warm_start]
    warm_trajectory = None
    if warm_start == "supplied":
        try:
            q, qd, qdd = trajectory_from_msg(msg.warm_start_trajectory)
        except TrajectoryError as exc:
            text = f"options.warm_start_trajectory: {exc}"
            raise OptionsError(text) from None
        warm_trajectory = (q, qd, qdd)
    start = [float(v) for v in msg.start_configuration]
    return dataclasses.replace(
        defaults,
        alpha=float(msg.alpha),
        beta=float(msg.beta),
        gamma=float(msg.gamma),
        tune_alpha_beta=bool(msg.tune_alpha_beta),
        optimise_start=bool(msg.optimise_start),
        start_configuration=tuple(start) if start else None,
        discretisation=_DISCRETISATION_CODES[msg.discretisation],  # type: ignore[arg-type]
        bspline_knots=int(msg.bspline_knots) or defaults.bspline_knots,
        bspline_refine=bool(msg.bspline_refine),
        solver=msg.solver or defaults.solver,
        max_iterations=int(msg.max_iterations) or defaults.max_iterations,
        max_time_s=float(msg.max_time_s) if msg.max_time_s > 0.0 else None,
        tolerance=float(msg.tolerance) or defaults.tolerance,
        warm_start=warm_start,  # type: ignore[arg-type]
        warm_start_trajectory=warm_trajectory,
        cost=msg.cost or defaults.cost,  # type: ignore[arg-type]
        rate_bound=msg.rate_bound or defaults.rate_bound,  # type: ignore[arg-type]
        perception_set=msg.perception_set or defaults.perception_set,
        delay_window_s=float(msg.delay_window_s) or defaults.delay_window_s,
        jerk_limit=bool(msg.jerk_limit),
    )


# -- trajectories -----------------------------------------------------------------------


def trajectory_to_msg(
    q: NDArray[np.float64],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64],
    dt_s: float,
    *,
    stamp_ns: int = 0,
) -> JointTrajectory:
    """Build a JointTrajectory: one point per sample, ``time_from_start = i * dt_s``.

    Args:
        q: (N, 7) positions in JOINT_NAMES order, rad / m.
        qd: (N, 7) velocities.
        qdd: (N, 7) accelerations.
        dt_s: sample period, s.
        stamp_ns: header stamp, ns (0: start on receipt).
    """
    msg = JointTrajectory()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.joint_names = list(JOINT_NAMES)
    for i in range(np.asarray(q).shape[0]):
        point = JointTrajectoryPoint()
        point.positions = [float(v) for v in q[i]]
        point.velocities = [float(v) for v in qd[i]]
        point.accelerations = [float(v) for v in qdd[i]]
        point.time_from_start = seconds_to_duration(i * dt_s)
        msg.points.append(point)
    return msg


def trajectory_from_msg(
    msg: JointTrajectory, *, dt_s: float = KUKA_PERIOD_S
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Read (q, qd, qdd) in JOINT_NAMES order from a sampled JointTrajectory.

    Args:
        msg: a trajectory with all 7 joints, positions, velocities and accelerations at
            every point, ``time_from_start = i * dt_s``.
        dt_s: the expected sample period, s.

    Raises:
        TrajectoryError: naming the field and point index.
    """
    names = list(msg.joint_names)
    missing = [n for n in JOINT_NAMES if n not in names]
    if missing or len(names) != len(JOINT_NAMES):
        text = f"joint_names: need exactly {', '.join(JOINT_NAMES)}, got {names}"
        raise TrajectoryError(text)
    order = [names.index(n) for n in JOINT_NAMES]
    arrays: dict[str, list[list[float]]] = {"positions": [], "velocities": [], "accelerations": []}
    for i, point in enumerate(msg.points):
        t = point.time_from_start.sec + point.time_from_start.nanosec * 1e-9
        if not math.isclose(t, i * dt_s, abs_tol=1e-6):
            text = f"points[{i}].time_from_start: {t} s, expected {i * dt_s:.3f} s (12 ms samples)"
            raise TrajectoryError(text)
        for field, values in arrays.items():
            row = list(getattr(point, field))
            if len(row) != len(names):
                text = f"points[{i}].{field}: {len(row)} values for {len(names)} joints"
                raise TrajectoryError(text)
            values.append([row[j] for j in order])
    if len(msg.points) < 2:
        text = f"points: need at least 2 points, got {len(msg.points)}"
        raise TrajectoryError(text)
    return (
        np.array(arrays["positions"], dtype=float),
        np.array(arrays["velocities"], dtype=float),
        np.array(arrays["accelerations"], dtype=float),
    )


# -- report -----------------------------------------------------------------------------


def _floats(values: Any) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def report_to_msg(result: PlanResult, *, frame_id: str = "occupant_head") -> PlanReport:
    """Build the PlanReport of a planning result (header stamp left to the caller).

    Args:
        result: the planner's result.
        frame_id: the head frame name.
    """
    msg = PlanReport()
    msg.header.frame_id = frame_id
    msg.success = bool(result.success)
    msg.status = str(result.status)
    msg.iterations = max(int(result.iterations), 0)
    msg.solve_time_s = float(result.solve_time_s)
    msg.setup_time_s = float(result.setup_time_s)
    msg.cost_function = str(result.cost_function)
    msg.cost = float(result.cost)
    msg.standstill_cost = float(result.standstill_cost)
    thesis = result.thesis_terms or result.terms
    msg.thesis_cost = float(result.thesis_cost if result.thesis_cost is not None else result.cost)
    msg.cost_a_abs = float(thesis.get("a_abs", 0.0))
    msg.cost_a_dir = float(thesis.get("a_dir", 0.0))
    msg.cost_w_abs = float(thesis.get("w_abs", 0.0))
    msg.cost_w_dir = float(thesis.get("w_dir", 0.0))
    msg.cost_tuning = float(thesis.get("tuning", 0.0))
    if result.vestibular_cost is not None:
        msg.vestibular_cost = float(result.vestibular_cost)
    msg.alpha = float(result.alpha)
    msg.beta = float(result.beta)
    msg.joint_names = list(JOINT_NAMES)
    msg.start_configuration = _floats(result.q0)
    verification = result.verification
    msg.peak_position_use = _floats(verification.position_use)
    msg.peak_velocity_use = _floats(verification.velocity_use)
    msg.peak_acceleration_use = _floats(verification.acceleration_use)
    msg.peak_jerk_use = _floats(verification.jerk_use)
    msg.acceleration_profile = verification.acceleration_profile
    msg.violations = max(int(result.violations), 0)
    msg.rms_specific_force = _floats(result.rms_specific_force)[:3]
    msg.rms_angular_velocity = _floats(result.rms_angular_velocity)[:3]
    if result.rate_bound is not None:
        msg.rate_bound = result.rate_bound_option
        msg.peak_rate_bound_use = float(result.rate_bound.peak_use)
        msg.rate_bound_violations = int(result.rate_bound.n_violations)
    report = result.perception
    if report is not None:
        _perception_to_msg(report, msg)
        msg.vestibular_cost_axes = [float(result.vestibular_terms[a]) for a in AXES]
    return msg


def _nan(value: float | None) -> float:
    return float("nan") if value is None else float(value)


def _none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


_METRICS = ("rmse", "correlation", "delay_s", "delay_correlation")


def _perception_to_msg(report: FidelityReport, msg: PlanReport) -> None:
    msg.perception_set = report.parameter_set
    msg.perception_axes = list(AXES)
    msg.perception_thresholds = _floats(report.thresholds)
    msg.perceived_error = float(report.perceived_error)
    for pair in ("perceived", "raw"):
        metrics = getattr(report, pair)
        for name in _METRICS:
            setattr(msg, f"{pair}_{name}", [_nan(getattr(metrics[a], name)) for a in AXES])
    cues = report.false_cues
    msg.false_cue_samples = [int(cues.samples[a]) for a in AXES]
    msg.false_cue_time_s = [float(cues.time_s[a]) for a in AXES]
    msg.false_cue_total_s = float(cues.total_time_s)


def perception_series_to_msg(
    report: FidelityReport, dt_s: float, *, frame_id: str = "occupant_head"
) -> PerceivedMotionSeries:
    """The perceived reference and plan, sample by sample (header stamp left to the caller).

    Args:
        report: the plan's fidelity report (its perceived signals and false cues).
        dt_s: the sample period, s.
        frame_id: the head frame name.
    """
    msg = PerceivedMotionSeries()
    msg.header.frame_id = frame_id
    msg.sample_period_s = float(dt_s)
    msg.perception_set = report.parameter_set
    msg.axes = list(AXES)
    msg.thresholds = _floats(report.thresholds)
    msg.perceived_reference = _floats(report.perceived_reference)
    msg.perceived_plan = _floats(report.perceived_simulator)
    msg.false_cue = [int(v) for v in np.asarray(report.false_cue_mask, dtype=np.uint8).ravel()]
    return msg


def perception_from_report(msg: PlanReport) -> dict[str, Any] | None:
    """The ``perception`` object of the summary JSON, rebuilt from a PlanReport.

    The same keys as :meth:`rms_planner.perception.FidelityReport.as_json` (None for an
    undefined correlation), plus ``thresholds``; None if the report carries no metrics.
    """
    axes = list(msg.perception_axes)
    if not axes:
        return None
    thresholds = list(msg.perception_thresholds)

    def pair(name: str) -> dict[str, dict[str, float | None]]:
        columns = {m: list(getattr(msg, f"{name}_{m}")) for m in _METRICS}
        return {
            a: {
                "rmse": float(columns["rmse"][i]),
                "correlation": _none(columns["correlation"][i]),
                "delay_s": float(columns["delay_s"][i]),
                "delay_correlation": _none(columns["delay_correlation"][i]),
            }
            for i, a in enumerate(axes)
        }

    perceived = pair("perceived")
    time_s = {a: float(v) for a, v in zip(axes, msg.false_cue_time_s, strict=True)}
    return {
        "parameter_set": msg.perception_set,
        "thresholds": {a: float(v) for a, v in zip(axes, thresholds, strict=True)},
        "raw": pair("raw"),
        "perceived": perceived,
        "false_cues": {
            "samples": {a: int(v) for a, v in zip(axes, msg.false_cue_samples, strict=True)},
            "time_s": time_s,
            "total_time_s": float(msg.false_cue_total_s),
            "rotation_time_s": float(sum(time_s[a] for a in axes[3:])),
            "specific_force_time_s": float(sum(time_s[a] for a in axes[:3])),
        },
        "perceived_error": float(msg.perceived_error),
        "perceived_error_per_axis": {
            a: perceived[a]["rmse"] / thresholds[i] for i, a in enumerate(axes)
        },
    }
