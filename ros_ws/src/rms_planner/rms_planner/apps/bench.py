"""Benchmark of the offline planner: ``python -m rms_planner.apps.bench`` (entry point ``bench``).

Plans the overtaking manoeuvre at 10 m/s (``bags/overtaking_10mps``) and prints ONE
JSON line per run:

Solvers: ``riccati`` (the default, :mod:`rms_planner.ocp.solvers.riccati.ipm`), ``ipopt`` (the
reference) and ``fatrop``, each case with each unless ``--solver`` picks one.

* case ``overtaking_10mps``: full resolution with each solver (each run then repeated as
  ``overtaking_10mps_cached``: the same plan with the NLP structure and solver cached, as
  the planner node plans a second request), and the k = 21 B-spline
  (IPOPT; riccati and FATROP need the stage structure), alpha = beta = 0.3, gamma = 0.8 fixed,
  q0 fixed, warm start from standstill;
* case ``tuned``: q0, alpha, beta free, gamma = 0.2 (thesis §5.5), full resolution;
* case ``vestibular``: the vestibular cost (perceived error per head axis over its
  threshold, the filters' states in the OCP), gamma = 0.8, q0 fixed, full resolution, with
  each solver, and with riccati and IPOPT under the per-axis rate bound
  (``rate_bound: perception``);
* cases ``horizon_12s`` / ``horizon_24s`` / ``horizon_48s``: the manoeuvre repeated 1, 2,
  4 times, full resolution (solve time vs horizon);
* case ``jerk_sweep`` (IPOPT, or the first ``--solver``; full, alpha = beta = 0.3,
  gamma = 0.8, q0 fixed): overtaking
  10 m/s with the jerk limits of ``config/limits.yaml``, twice and half of them, and
  without a jerk limit (held accelerations); overtaking 18 m/s and the landing with and
  without the limit (case names ``jerk_sweep_<manoeuvre>_<factor | none>``). Each line
  adds ``jerk_scale`` (null: no limit), ``peak_jerk`` (per joint, rad/s^3 / m/s^3) and
  ``drive``: the plan run through the playback's drive model
  (rms_playback's ``follow_commands`` component, default parameters), ``perceived_difference_rms`` /
  ``perceived_difference_max`` ([x, y, z] specific force at the head, followed vs the
  delayed command, m/s^2, by numeric Pinocchio) and ``tracking_error_max`` (per joint).

* case ``manoeuvres``: the ISO 3888-2 lane changes ``double_lane_change_10mps`` and
  ``double_lane_change_18mps`` (dynamic vehicle model, tyres saturated at 18 m/s), full
  resolution, alpha = beta = 0.3, gamma = 0.8, q0 fixed, per solver.

Run only with ``--case`` (minutes each):

* case ``country_road``: the two-minute ``country_road_120s`` ride (10 001 samples),
  full resolution, alpha = beta = 0.3, gamma = 0.8, riccati and IPOPT with up to 3000
  iterations (FATROP's setup grows with N^2: not run, a line says so);
* case ``horizon_600s``: the manoeuvre repeated 50 times (10 minutes, 50 001 samples),
  riccati and IPOPT (FATROP's setup grows with N^2: not run, a line says so);
* case ``hard``: cases that need many iterations: a sustained braking from 20 m/s at
  6 m/s^2 (:func:`braking_reference`, alpha = beta = 0.3, gamma = 0.8) and the landing at
  higher weights (alpha = beta = 0.9, gamma = 0.5), per solver.

* case ``optimum`` (``--of CASE``, default the default cases): each case's runs with the
  tight setting (objective scale 1e4, no certificate, up to 3000 iterations; riccati and
  IPOPT), then one line per case with the best cost, recorded for ``gap_to_optimum``
  (:mod:`rms_planner.apps.bench_optimum`).

After the runs, one ``agreement`` line per case that riccati and IPOPT both planned:
``cost_riccati``, ``cost_ipopt``, ``relative_difference``. ``--objective-scale 1000``
plans every case starting with that objective scale (the certificate of
``optimality_gap`` rescales further where it must); ``--inertia-scaling curvature``
gives every riccati plan that inertia correction (each line records its
``inertia_scaling``).

Each line holds at least: case, solver, discretisation, n_variables, iterations, status,
solve_time_s, setup_time_s, peak_rss_mb (the largest resident memory of the process
during the plan, sampled every 10 ms), cost, standstill_cost, violations,
gap_to_optimum (against the recorded optimum of the case, or null): the keys of
:meth:`rms_planner.offline.result.PlanResult.solver_details` and of
:meth:`~rms_planner.offline.result.PlanResult.summary` (the ``--summary-json`` document).
Timings are wall-clock on this machine; they are measured here, never asserted in tests.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import threading
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, TypedDict

import numpy as np
from numpy.typing import NDArray
from rms_common.components import load_component
from rms_common.constants import KUKA_PERIOD_S

from rms_planner.apps.bench_optimum import (
    OPTIMUM_ITERATIONS,
    OPTIMUM_SCALE,
    gap_to_optimum,
    read_optima,
    record_optima,
)
from rms_planner.config.paths import bags_dir
from rms_planner.judge.verify import perceived_motion
from rms_planner.offline.options import (
    INERTIA_SCALINGS,
    STAGE_SOLVERS,
    Discretisation,
    PlannerOptions,
    resolved_solver,
)
from rms_planner.reference.model import MotionReference
from rms_planner.robot.model import RobotModel, load_robot

if TYPE_CHECKING:
    from rms_planner.offline.result import PlanResult

CASES = (
    "overtaking_10mps",
    "tuned",
    "vestibular",
    "horizon",
    "jerk_sweep",
    "manoeuvres",
    "horizon_600s",
    "hard",
    "country_road",
    "optimum",
)

ON_DEMAND_CASES: tuple[str, ...] = ("horizon_600s", "hard", "country_road", "optimum")
"""Cases run only when asked for with ``--case`` (minutes each)."""

DEFAULT_CASES: tuple[str, ...] = tuple(c for c in CASES if c not in ON_DEMAND_CASES)

JERK_SCALES: tuple[float | None, ...] = (1.0, 2.0, 0.5, None)
"""The jerk limits of ``jerk_sweep``, as factors of the configured ones (None: no limit)."""

JERK_SWEEP_HARD: tuple[str, ...] = ("overtaking_18mps", "landing_impact")
"""Manoeuvres beyond the simulator, planned in ``jerk_sweep`` with and without the limit."""

MANOEUVRE_CASES: tuple[str, ...] = ("double_lane_change_10mps", "double_lane_change_18mps")
"""The dynamic-model lane changes of case ``manoeuvres``."""


def shipped_reference(name: str = "overtaking_10mps") -> MotionReference:
    """A shipped reference manoeuvre from ``bags/<name>``, named after it.

    Raises:
        ReferenceInputError: the shipped bag is missing or unreadable.
    """
    from rms_planner.reference.io import read_reference  # noqa: PLC0415  (scipy: heavy)

    ref = read_reference(bags_dir() / name)
    return MotionReference(
        ref.specific_force_head,
        ref.angular_velocity_head,
        name=name,
        frame_id=ref.frame_id,
        stamp_ns=ref.stamp_ns,
    )


def braking_reference(
    speed_mps: float = 20.0, deceleration_mps2: float = 6.0, name: str = "braking_20mps"
) -> MotionReference:
    """A sustained braking from ``speed_mps`` to rest, 1 s before and 2 s after, at 12 ms.

    The deceleration ramps in and out over 0.3 s (cosine), so it is held for most of the
    stop: far longer than the simulator can translate, a case for tilt coordination. The
    car pitches forward with it (first-order, 0.15 s, 0.6 deg per m/s^2), which gives the
    pitch rate. Specific force in the head frame (IMU convention): ``f_x`` negative while
    braking, ``f_z`` 9.81.

    Args:
        speed_mps: initial speed, m/s.
        deceleration_mps2: the held deceleration, m/s^2.
        name: the reference's name.

    Returns:
        The reference.
    """
    dt = KUKA_PERIOD_S
    ramp = 0.3
    hold = speed_mps / deceleration_mps2 - ramp  # the ramps lose half their area each
    t = np.arange(round((1.0 + 2 * ramp + hold + 2.0) / dt) + 1) * dt
    s = np.clip((t - 1.0) / ramp, 0.0, 1.0)
    e = np.clip((t - 1.0 - ramp - hold) / ramp, 0.0, 1.0)
    profile = 0.5 * (1.0 - np.cos(np.pi * s)) - 0.5 * (1.0 - np.cos(np.pi * e))
    decel = deceleration_mps2 * profile
    pitch = np.zeros_like(t)  # forward pitch, rad, first order towards 0.6 deg per m/s^2
    gain, tau = np.deg2rad(0.6), 0.15
    for k in range(t.size - 1):
        pitch[k + 1] = pitch[k] + dt / tau * (gain * decel[k] - pitch[k])
    force = np.zeros((t.size, 3))
    force[:, 0] = -decel
    force[:, 2] = 9.81
    rate = np.zeros((t.size, 3))
    rate[:, 1] = np.gradient(pitch, dt)
    return MotionReference(force, rate, name=name)


def repeated(reference: MotionReference, times: int, name: str) -> MotionReference:
    """The reference played ``times`` times in a row (one shared sample at each joint)."""
    f = [reference.specific_force_head] + [reference.specific_force_head[1:]] * (times - 1)
    w = [reference.angular_velocity_head] + [reference.angular_velocity_head[1:]] * (times - 1)
    return MotionReference(np.concatenate(f), np.concatenate(w), name=name)


def drive_following(result: PlanResult, robot: RobotModel) -> dict[str, object]:
    """The plan's commands through the playback's drive model: how differently it moves.

    Args:
        result: a plan.
        robot: the robot it was planned for (the drives saturate at its limits).

    Returns:
        ``perceived_difference_rms`` / ``perceived_difference_max`` ([x, y, z] m/s^2),
        ``tracking_error_max`` (per joint) and ``delay_s``.
    """
    follow_commands = load_component("rms_playback", "follow_commands")
    limits_type = load_component("rms_playback", "joint_limits")
    limits = limits_type(
        joint_names=tuple(robot.joint_names),
        q_min=robot.q_min,
        q_max=robot.q_max,
        q_dot_max=robot.qd_max,
        q_ddot_max=robot.qdd_max,
        q_dddot_max=robot.qddd_max,
    )

    def perceive(
        q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        return perceived_motion(robot, q, qd, qdd)[0]

    figures: dict[str, object] = follow_commands(
        result.q,
        result.qd,
        result.qdd,
        limits=limits,
        period_s=float(result.t_s[1] - result.t_s[0]),
        commanded_specific_force=result.specific_force_head,
        perceive=perceive,
    )
    return figures


class PeakRss:
    """The largest resident memory of this process while the block runs (sampled, 10 ms).

    ``peak_bytes`` after the block. Read from ``/proc/self/statm`` (Linux); 0 elsewhere.
    """

    def __init__(self, period_s: float = 0.01) -> None:
        self.period_s = period_s
        self.peak_bytes = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="peak-rss", daemon=True)

    @staticmethod
    def _rss() -> int:
        try:
            with open("/proc/self/statm", encoding="ascii") as f:
                return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, IndexError):
            return 0

    def _watch(self) -> None:
        while not self._stop.is_set():
            self.peak_bytes = max(self.peak_bytes, self._rss())
            self._stop.wait(self.period_s)

    def __enter__(self) -> PeakRss:
        self.peak_bytes = self._rss()
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.peak_bytes = max(self.peak_bytes, self._rss())


@dataclass(frozen=True)
class Run:
    """One bench run.

    Attributes:
        case: the case name of the line.
        reference: the reference.
        options: the planner options.
        jerk_sweep: a ``jerk_sweep`` run (its line gets the drive-model figures).
        jerk_scale: the factor of the configured jerk limits (None: no jerk limit).
        cached: plan with the caches of the previous run (the same structure again:
            its setup time is that of a cached structure and solver).
    """

    case: str
    reference: MotionReference
    options: PlannerOptions
    jerk_sweep: bool = False
    jerk_scale: float | None = 1.0
    cached: bool = False


BENCH_SOLVERS: tuple[str, ...] = ("riccati", "ipopt", "fatrop")
"""The solvers each case runs with (``--solver`` picks one)."""


def _runs(args: argparse.Namespace, base: MotionReference) -> list[Run]:
    solvers = list(dict.fromkeys(args.solver)) if args.solver else list(BENCH_SOLVERS)
    discs: list[Discretisation] = (
        [args.discretisation] if args.discretisation else ["full", "bspline"]
    )
    cases = [args.case] if args.case else list(DEFAULT_CASES)
    if args.case == "optimum":
        cases = [args.of] if args.of else list(DEFAULT_CASES)
        solvers = [s for s in solvers if s != "fatrop"]  # no objective scaling
    if args.quick:
        cases = ["overtaking_10mps"]
    runs: list[Run] = []
    unsupported: list[tuple[str, str, str]] = []
    fixed = PlannerOptions(alpha=0.3, beta=0.3, gamma=0.8)
    if args.case == "optimum":
        fixed = replace(
            fixed,
            objective_scale=OPTIMUM_SCALE,
            optimality_gap=0.0,
            max_iterations=OPTIMUM_ITERATIONS,
        )
    if args.objective_scale != 1.0:
        fixed = replace(fixed, objective_scale=args.objective_scale)
    if "overtaking_10mps" in cases:
        for disc in discs:
            for solver in solvers:
                if disc == "bspline" and solver in STAGE_SOLVERS:
                    unsupported.append((base.name, solver, "bspline_k21"))
                    continue
                opts = replace(fixed, solver=solver, discretisation=disc, bspline_knots=21)
                runs.append(Run(base.name, base, opts))
                if disc == "full":  # the same again: setup with the structure cached
                    runs.append(Run(base.name + "_cached", base, opts, cached=True))
    if "tuned" in cases:
        for solver in solvers:
            opts = replace(
                fixed,
                alpha=0.5,
                beta=0.5,
                gamma=0.2,
                tune_alpha_beta=True,
                optimise_start=True,
                solver=solver,
            )
            runs.append(Run("tuned", base, opts))
    if "vestibular" in cases:
        for solver in solvers:
            opts = replace(fixed, solver=solver, cost="vestibular")
            runs.append(Run("vestibular", base, opts))
        for solver in solvers:
            if solver == "fatrop":
                continue
            opts = replace(fixed, solver=solver, cost="vestibular", rate_bound="perception")
            runs.append(Run("vestibular_axis_rate_bound", base, opts))
    if "horizon" in cases:
        for times in (1, 2, 4):
            ref = repeated(base, times, f"horizon_{12 * times}s")
            for solver in solvers:
                runs.append(Run(ref.name, ref, replace(fixed, solver=solver)))
    if "horizon_600s" in cases:
        ref = repeated(base, 50, "horizon_600s")
        for solver in solvers:
            if solver == "fatrop":
                unsupported.append((ref.name, solver, "full"))
                continue
            runs.append(Run(ref.name, ref, replace(fixed, solver=solver)))
    if "hard" in cases:
        braking = braking_reference()
        landing = shipped_reference("landing_impact")
        for solver in solvers:
            # 500 iterations (the default limit) do not suffice for the braking (576 here).
            opts = replace(fixed, solver=solver, max_iterations=3000)
            runs.append(Run(braking.name, braking, opts))
            heavy = replace(fixed, alpha=0.9, beta=0.9, gamma=0.5, solver=solver)
            runs.append(Run("landing_impact_heavy_weights", landing, heavy))
    if "manoeuvres" in cases:
        for name in MANOEUVRE_CASES:
            ref = shipped_reference(name)
            for solver in solvers:
                runs.append(Run(name, ref, replace(fixed, solver=solver)))
    if "country_road" in cases:
        ref = shipped_reference("country_road_120s")
        for solver in solvers:
            if solver == "fatrop":
                unsupported.append((ref.name, solver, "full"))
                continue
            # 500 iterations (the default limit) do not suffice for this noisy ride.
            opts = replace(fixed, solver=solver, max_iterations=3000)
            runs.append(Run(ref.name, ref, opts))
    if "jerk_sweep" in cases:
        # IPOPT unless a solver is named: at the default tolerance the thesis cost stops
        # early (README, objective_scale) and riccati's 2x-limit plan ends above its 1x one.
        sweep_solver = solvers[0] if args.solver else "ipopt"
        hard = [shipped_reference(name) for name in JERK_SWEEP_HARD]
        for ref, scales in [(base, JERK_SCALES)] + [(h, (1.0, None)) for h in hard]:
            for scale in scales:
                opts = replace(fixed, jerk_limit=scale is not None, solver=sweep_solver)
                name = f"jerk_sweep_{ref.name}_{'none' if scale is None else scale}"
                runs.append(Run(name, ref, opts, jerk_sweep=True, jerk_scale=scale))
    if args.inertia_scaling != "identity":
        runs = [
            replace(r, options=replace(r.options, inertia_scaling=args.inertia_scaling))
            if resolved_solver(r.options) == "riccati"
            else r
            for r in runs
        ]
    for case, solver, label in unsupported:
        why = (
            f"unsupported: {solver} needs the stage structure of 'full'"
            if label != "full"
            else "not run: FATROP's setup in CasADi grows with N^2 (361 s at 4 000 stages; "
            "hours at 50 000)"
        )
        print(
            json.dumps({"case": case, "solver": solver, "discretisation": label, "status": why}),
            flush=True,
        )
    return runs


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; one JSON line per run on stdout.

    Args:
        argv: command-line arguments (default: ``sys.argv[1:]``).

    Returns:
        0 if every run converged without violations, 1 otherwise.
    """
    parser = argparse.ArgumentParser(prog="bench", description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=CASES, help="run only this case")
    parser.add_argument(
        "--solver",
        choices=BENCH_SOLVERS,
        action="append",
        help="only this solver (repeat for several)",
    )
    parser.add_argument("--discretisation", choices=("full", "bspline"), help="only this one")
    parser.add_argument("--quick", action="store_true", help="only the overtaking case")
    parser.add_argument(
        "--objective-scale",
        type=float,
        default=1.0,
        help="objective_scale every plan starts with (the certificate rescales further "
        "where it must)",
    )
    parser.add_argument(
        "--inertia-scaling",
        choices=INERTIA_SCALINGS,
        default="identity",
        help="inertia_scaling of every riccati plan (IPOPT and FATROP keep their own)",
    )
    parser.add_argument(
        "--of",
        choices=[c for c in CASES if c != "optimum"],
        help="with --case optimum: the case whose optimum to compute (default: the default cases)",
    )
    args = parser.parse_args(argv)
    if args.of and args.case != "optimum":
        parser.error("--of needs --case optimum")

    from rms_planner.offline.planner import clear_caches, plan  # noqa: PLC0415  (casadi: heavy)

    robot = load_robot()
    base = shipped_reference()
    ok = True
    optimum = args.case == "optimum"
    best = read_optima()
    costs: dict[tuple[str, str], dict[str, float]] = {}
    for run in _runs(args, base):
        if optimum and run.cached:
            continue
        if not run.cached:
            clear_caches()  # setup times of a first plan (the compiled library stays cached)
        planned_for = robot
        if run.jerk_scale is not None and run.jerk_scale != 1.0:
            planned_for = dataclasses.replace(robot, qddd_max=robot.qddd_max * run.jerk_scale)
        with PeakRss() as rss:
            result = plan(run.reference, run.options, robot=planned_for)
        line = {"case": run.case, **result.solver_details(), **result.summary()}
        key = f"{run.case.removesuffix('_cached')}/{line['discretisation']}"
        if optimum:
            line = {**line, "case": "optimum", "of": run.case}
        else:
            line["gap_to_optimum"] = gap_to_optimum(float(result.cost), best.get(key))
        line["peak_rss_mb"] = round(rss.peak_bytes / 2**20, 1)
        line["horizon_s"] = round(run.reference.duration_s, 3)
        line["inertia_scaling"] = run.options.inertia_scaling
        if run.jerk_sweep:
            line["jerk_scale"] = run.jerk_scale
            peak = np.abs(result.jerk).max(axis=0)
            line["peak_jerk"] = dict(zip(robot.joint_names, map(float, peak), strict=True))
            line["drive"] = drive_following(result, robot)
        print(json.dumps(line), flush=True)
        costs.setdefault((run.case, str(line["discretisation"])), {})[result.solver] = float(
            result.cost
        )
        # Without a jerk limit the plan breaks the jerk limits on purpose (a comparison).
        ok = ok and (result.success or run.jerk_scale is None)
    for agreed in agreement(costs):
        print(json.dumps(agreed), flush=True)
    if optimum:
        for line in record_optima(costs):
            print(json.dumps(line), flush=True)
    return 0 if ok else 1


class AgreementLine(TypedDict):
    """The line comparing riccati's and IPOPT's cost of one case (:func:`agreement`)."""

    case: str
    discretisation: str
    agreement: bool
    cost_riccati: float
    cost_ipopt: float
    relative_difference: float


def agreement(costs: dict[tuple[str, str], dict[str, float]]) -> list[AgreementLine]:
    """One line per case planned by ``riccati`` and IPOPT: both costs and their difference.

    Args:
        costs: (case, discretisation) -> solver -> the plan's cost.

    Returns:
        Lines with ``case``, ``discretisation``, ``cost_riccati``, ``cost_ipopt`` and
        ``relative_difference`` (riccati - ipopt) / ipopt.
    """
    lines: list[AgreementLine] = []
    for (case, disc), by_solver in costs.items():
        if "riccati" in by_solver and "ipopt" in by_solver:
            a, b = by_solver["riccati"], by_solver["ipopt"]
            lines.append(
                {
                    "case": case,
                    "discretisation": disc,
                    "agreement": True,
                    "cost_riccati": a,
                    "cost_ipopt": b,
                    "relative_difference": (a - b) / abs(b) if b else float("inf"),
                }
            )
    return lines


if __name__ == "__main__":
    sys.exit(main())
