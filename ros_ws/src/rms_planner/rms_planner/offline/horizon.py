"""The receding horizon's terms: its window and step in samples, and the checks of its options.

A receding-horizon plan (:mod:`rms_planner.offline.receding`) solves the offline problem
over a window of ``W`` samples, commits its first ``m`` (the step), and solves the next
window from the committed state. Two bounds on the options, checked before anything is
solved (each error names its option):

* the window is at least :func:`shortest_window_s`: the time the slowest axis needs to
  stop from its acceleration limit (at rest otherwise) with its jerk limit, ``(1 + sqrt 2)
  qdd_max / qddd_max`` (0.48 s for the KR 500: 0.2 s to ramp the acceleration to 0, then
  ``sqrt 2`` times that to bring the velocity gained back to 0). A shorter window could not
  use an axis' full acceleration and still end at rest: the terminal condition would rule
  the plan, not the reference.
* the step is one sample at least and the window at most: the committed part must lie in
  the window that planned it.

Recursive feasibility does not rest on these bounds but on the terminal condition (every
window ends at rest within the limits, as the full-horizon problem does): the previous
window's solution shifted by the step and held at rest is feasible for the next window.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from rms_common.constants import KUKA_PERIOD_S

from rms_planner.errors import OptionsError
from rms_planner.offline.options import PLANNINGS, PlannerOptions, resolved_solver

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

    from rms_planner.robot.model import RobotModel

PREVIEWS: tuple[str, ...] = ("oracle", "hold")
"""What a window knows of the reference: its true future, or the current sample held."""

MODES: tuple[str, ...] = ("converged", "rti")
"""How each window is solved: to convergence, or one Newton step per control step (RTI)."""


def shortest_window_s(qdd_max: ArrayLike, qddd_max: ArrayLike) -> float:
    """The shortest window: the slowest axis' time to stop from full acceleration, s.

    From ``qd = 0, qdd = A`` the jerk ``-J`` takes the acceleration to 0 in ``A / J``,
    gaining the velocity ``A^2 / (2 J)``; from there the quickest jerk-limited stop (a
    triangle of accelerations, the velocity being below ``A^2 / J``) takes
    ``2 sqrt(v / J) = sqrt(2) A / J``.

    Args:
        qdd_max: (7,) acceleration limits.
        qddd_max: (7,) jerk limits.
    """
    ratio = np.asarray(qdd_max, dtype=np.float64) / np.asarray(qddd_max, dtype=np.float64)
    return float((1.0 + math.sqrt(2.0)) * np.max(ratio))


def samples(duration_s: float, dt_s: float = KUKA_PERIOD_S) -> int:
    """The number of periods in a duration (rounded to the nearest, at least 1)."""
    return max(1, round(float(duration_s) / dt_s))


def _number(name: str, value: object) -> float:
    try:
        v = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        msg = f"{name}: need a number of seconds, got {value!r}"
        raise OptionsError(msg) from None
    if not (math.isfinite(v) and v > 0.0):
        msg = f"{name}: need a positive number of seconds, got {v}"
        raise OptionsError(msg)
    return v


def check_window(window_s: object, qdd_max: ArrayLike, qddd_max: ArrayLike, name: str) -> float:
    """A window length, at least :func:`shortest_window_s`; returns it, s.

    Raises:
        OptionsError: naming ``name``: not a positive number, or too short.
    """
    w = _number(name, window_s)
    shortest = shortest_window_s(qdd_max, qddd_max)
    if w < shortest:
        msg = (
            f"{name}: a window of {w:g} s is shorter than the time to stop from full "
            f"acceleration within the limits ({shortest:.3f} s)"
        )
        raise OptionsError(msg)
    return w


def check_step(step_s: object, window_s: float, name: str) -> float:
    """A step: at least one sample, at most the window; returns it, s.

    Raises:
        OptionsError: naming ``name``.
    """
    m = _number(name, step_s)
    if samples(m) > samples(window_s):
        msg = f"{name}: a step of {m:g} s is longer than the window ({window_s:g} s)"
        raise OptionsError(msg)
    return m


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    """``value`` one of ``choices``.

    Raises:
        OptionsError: naming ``name``.
    """
    if value not in choices:
        msg = f"{name}: unknown value {value!r}; expected one of {choices}"
        raise OptionsError(msg)


def _receding_fit(options: PlannerOptions) -> str | None:
    """Why the other options do not fit ``planning: receding``, or None."""
    if options.discretisation != "full":
        return 'needs discretisation "full"'
    if resolved_solver(options) != "riccati":
        return 'needs solver "riccati" (or "auto" where a C compiler is found)'
    if not options.jerk_limit:
        return "needs jerk_limit (a window starts from a state with an acceleration)"
    if options.tune_alpha_beta or options.optimise_start:
        return "needs alpha, beta and the start pose fixed (tune_alpha_beta, optimise_start)"
    if options.warm_start != "zero":
        return 'needs warm_start "zero" (each window starts from the shifted previous one)'
    return None


def check_planning(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    """``planning``: a known value, and for ``receding`` the options it needs.

    Raises:
        OptionsError: naming ``planning``.
    """
    check_choice("planning", options.planning, PLANNINGS)
    if options.planning == "receding":
        why = _receding_fit(options)
        if why is not None:
            msg = f"planning: 'receding' {why}"
            raise OptionsError(msg)


def check_receding_window(options: PlannerOptions, robot: RobotModel, _n: int | None) -> None:
    """``receding_window_s``: see :func:`check_window`."""
    check_window(options.receding_window_s, robot.qdd_max, robot.qddd_max, "receding_window_s")


def check_receding_step(options: PlannerOptions, _robot: RobotModel, _n: int | None) -> None:
    """``receding_step_s``: see :func:`check_step` (the window checked before)."""
    check_step(options.receding_step_s, float(options.receding_window_s), "receding_step_s")


__all__ = [
    "MODES",
    "PREVIEWS",
    "check_choice",
    "check_planning",
    "check_receding_step",
    "check_receding_window",
    "check_step",
    "check_window",
    "samples",
    "shortest_window_s",
]
