"""The model-predictive rows of the comparison: ``mpc_<preview>_<H>s``.

Model-predictive cueing as it is used today (e.g. Katliar et al. on the CyberMotion
Simulator): at every 12 ms step the offline problem over a window of H seconds from the
current state, its first step applied (:mod:`rms_planner.offline.receding`, the same
robot, limits, jerk bound, rate bound and thesis cost as the ``offline_full`` row, the
common weights and the online planner's start pose). Two previews per window length:
``oracle`` (the reference's true future over the window) and ``hold`` (the current
sample held: no preview, what an online planner knows). The method name carries both:
``mpc_oracle_1s``, ``mpc_hold_3s``. Each row's ``extra`` has the time per step (p50,
p99, max) against the 12 ms cycle, the windows, iterations, the real-time iteration's
fallbacks (converged solves), steps not taken and halvings, and whether every window was
feasible and ended at rest.
"""

from __future__ import annotations

import re
import time

import numpy as np
from numpy.typing import NDArray
from rms_common.constants import KUKA_PERIOD_S

from rms_planner.apps.compare.rows import COMMON_ALPHA, COMMON_BETA, COMMON_GAMMA, MethodTrajectory
from rms_planner.errors import OptionsError
from rms_planner.ocp.problem import JointLimits
from rms_planner.ocp.stage import StageLayout, StageLibrary, stage_library
from rms_planner.offline.horizon import MODES, PREVIEWS, check_choice, check_step, check_window
from rms_planner.offline.receding import RecedingSettings, WindowModel, run_receding
from rms_planner.reference.preprocess import PreparedReference
from rms_planner.robot.kinematics import head_motion_function
from rms_planner.robot.model import RobotModel

DEFAULT_MPC_WINDOWS_S: tuple[float, ...] = (1.0, 3.0)
"""The window lengths of the default MPC rows, s."""

DEFAULT_MPC_MODE = "rti"
"""How each step is solved by default: one Newton step of the barrier problem from the shifted
primal-dual point (the real-time iteration, :mod:`rms_planner.ocp.solvers.riccati.rti`)."""

_NAME = re.compile(r"^mpc_([a-z_]+?)_([0-9]+(?:\.[0-9]+)?)s$")

_LIBRARIES: dict[int, tuple[RobotModel, StageLibrary]] = {}


def mpc_methods(windows_s: tuple[float, ...] = DEFAULT_MPC_WINDOWS_S) -> tuple[str, ...]:
    """The row names of the window lengths: ``mpc_oracle_<H>s``, ``mpc_hold_<H>s`` each."""
    return tuple(f"mpc_{p}_{float(h):g}s" for h in windows_s for p in PREVIEWS)


def is_mpc(method: str) -> bool:
    """A method named as an MPC row (``mpc_...``)."""
    return method.startswith("mpc_")


def parse_mpc(method: str) -> tuple[str, float]:
    """The preview and the window (s) of an MPC row's name.

    Raises:
        OptionsError: naming ``preview`` (an unknown preview) or ``methods`` (a name not
            of the form ``mpc_<preview>_<H>s``).
    """
    match = _NAME.match(method)
    if match is None:
        msg = f"methods: {method!r} is not an MPC row mpc_<preview>_<H>s (e.g. mpc_oracle_1s)"
        raise OptionsError(msg)
    preview, window = match.group(1), float(match.group(2))
    check_choice("preview", preview, PREVIEWS)
    return preview, window


def check_mpc(methods: tuple[str, ...], robot: RobotModel, *, step_s: float, mode: str) -> None:
    """Check the MPC rows among ``methods`` and their step and mode, before any row runs.

    Raises:
        OptionsError: naming ``methods`` or ``preview`` (a bad row name),
            ``--mpc-windows`` (shorter than the time to stop), ``--mpc-step`` (longer than
            the window) or ``--mpc-mode``.
    """
    check_choice("--mpc-mode", mode, MODES)
    for method in methods:
        if is_mpc(method):
            _, window_s = parse_mpc(method)
            name = f"--mpc-windows ({method})"
            window = check_window(window_s, robot.qdd_max, robot.qddd_max, name)
            check_step(step_s, window, "--mpc-step")


def _library(robot: RobotModel) -> StageLibrary:
    """The stage functions of the thesis cost with bounded jerk (compiled, cached)."""
    hit = _LIBRARIES.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    layout = StageLayout(tuned=False, n_filter=0, n_rate=1, jerk=True)
    library = stage_library(head_motion_function(robot), layout=layout)
    _LIBRARIES[id(robot)] = (robot, library)
    return library


def run_mpc(
    prep: PreparedReference,
    robot: RobotModel,
    q0: NDArray[np.float64],
    method: str,
    *,
    step_s: float = KUKA_PERIOD_S,
    mode: str = DEFAULT_MPC_MODE,
    max_iterations: int | None = None,
) -> MethodTrajectory:
    """Run one MPC row on a reference (module docstring).

    Args:
        prep: the prepared reference.
        robot: the robot model.
        q0: (7,) the start pose (at rest).
        method: ``mpc_<preview>_<H>s``.
        step_s: the part of each window applied, s (one 12 ms sample by default).
        mode: ``"rti"`` or ``"converged"``.
        max_iterations: the converged solve's iteration limit (None: 500).

    Returns:
        The applied trajectory with its timings in ``extra``.

    Raises:
        OptionsError: a bad name, preview, mode, window or step (before anything is solved).
    """
    preview, window_s = parse_mpc(method)
    check_choice("mode", mode, MODES)
    limits = JointLimits.from_robot(robot)
    settings = RecedingSettings(window_s=window_s, step_s=step_s, preview=preview, mode=mode)
    settings.check(limits)
    started = time.perf_counter()
    model = WindowModel(
        library=_library(robot),
        limits=limits,
        filter_dynamics=None,
        alpha=COMMON_ALPHA,
        beta=COMMON_BETA,
        gamma=COMMON_GAMMA,
        max_iterations=500 if max_iterations is None else int(max_iterations),
    )
    run = run_receding(prep, q0, model, settings)
    times = run.step_time_stats()
    return MethodTrajectory(
        q=run.q,
        qd=run.qd,
        qdd=run.qdd,
        compute_time_s=time.perf_counter() - started,
        acceleration_profile="linear",
        extra={
            "preview": preview,
            "window_s": window_s,
            "step_s": float(step_s),
            "mode": mode,
            "windows": run.n_windows,
            "iterations": int(np.sum(run.iterations)),
            "rti_fallbacks": run.fallbacks,
            "rti_zero_steps": run.zero_steps,
            "rti_backtracks": run.backtracks,
            "every_window_feasible": run.feasible,
            "window_end_rest_max": float(np.max(run.end_rest)),
            "step_time_p50_s": times["p50_s"],
            "step_time_p99_s": times["p99_s"],
            "step_time_max_s": times["max_s"],
            "steps_within_cycle": float(np.mean(run.step_times_s <= KUKA_PERIOD_S)),
            "cycle_s": KUKA_PERIOD_S,
        },
    )


__all__ = [
    "DEFAULT_MPC_MODE",
    "DEFAULT_MPC_WINDOWS_S",
    "check_mpc",
    "is_mpc",
    "mpc_methods",
    "parse_mpc",
    "run_mpc",
]
