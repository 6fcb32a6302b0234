"""Benchmark of the offline planner: ``python -m rms_planner.bench`` (entry point ``bench``).

Plans the overtaking manoeuvre at 10 m/s (``bags/overtaking_10mps``, or a generated 12 s
double lane change when the bag is missing: case ``overtaking_10mps_generated``) and
prints ONE JSON line per run:

* case ``overtaking_10mps``: full resolution with each solver, and the k = 21 B-spline
  (IPOPT; FATROP needs the stage structure), alpha = beta = 0.3, gamma = 0.8 fixed,
  q0 fixed, warm start from standstill;
* case ``tuned``: q0, alpha, beta free, gamma = 0.2 (thesis §5.5), full resolution;
* cases ``horizon_12s`` / ``horizon_24s`` / ``horizon_48s``: the manoeuvre repeated 1, 2,
  4 times, full resolution (solve time vs horizon).

Each line holds at least: case, solver, discretisation, n_variables, iterations, status,
solve_time_s, setup_time_s, cost, standstill_cost, violations (see
:meth:`rms_planner.result.PlanResult.summary`). Timings are wall-clock on this machine;
they are measured here, never asserted in tests.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from rms_planner import KUKA_PERIOD_S
from rms_planner.errors import RmsError
from rms_planner.options import PlannerOptions
from rms_planner.reference import MotionReference

GRAVITY_M_S2 = 9.81
CASES = ("overtaking_10mps", "tuned", "horizon")


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


def generated_double_lane_change(
    speed_m_s: float = 10.0, duration_s: float = 12.0, offset_m: float = 3.5
) -> MotionReference:
    """A 12 s double lane change (ISO 3888-1 layout) felt by the driver, generated.

    Lanes: 15 m entry, 30 m transition, 25 m offset lane (3.5 m), 25 m transition, 15 m
    exit, driven at constant speed after 0.5 s at rest-equivalent straight driving. The
    lateral path uses quintic smooth steps; the specific force in the vehicle (head)
    frame is the centripetal acceleration plus gravity, the angular velocity the yaw rate.

    Args:
        speed_m_s: vehicle speed, m/s.
        duration_s: horizon, s.
        offset_m: lateral offset of the middle lane, m.

    Returns:
        The reference, named ``overtaking_10mps_generated``.
    """
    n = round(duration_s / KUKA_PERIOD_S) + 1
    t = np.arange(n) * KUKA_PERIOD_S
    x = speed_m_s * (t - 0.5)
    y = offset_m * (_smoothstep((x - 15.0) / 30.0) - _smoothstep((x - 70.0) / 25.0))
    dy_dx = np.gradient(y, x)
    d2y_dx2 = np.gradient(dy_dx, x)
    heading = np.arctan(dy_dx)
    curvature = d2y_dx2 / (1.0 + dy_dx**2) ** 1.5
    yaw_rate = speed_m_s * curvature * np.cos(heading)
    f = np.zeros((n, 3))
    f[:, 1] = speed_m_s * yaw_rate  # centripetal, to the left for a left turn
    f[:, 2] = GRAVITY_M_S2
    w = np.zeros((n, 3))
    w[:, 2] = yaw_rate
    return MotionReference(f, w, name="overtaking_10mps_generated")


def overtaking_reference() -> MotionReference:
    """The 10 m/s overtaking reference from ``bags/overtaking_10mps`` (or generated)."""
    try:
        from rms_planner.paths import bags_dir  # noqa: PLC0415
        from rms_planner.reference_io import read_reference  # noqa: PLC0415

        path = bags_dir() / "overtaking_10mps"
        if path.exists():
            ref = read_reference(path)
            return MotionReference(
                ref.specific_force_head,
                ref.angular_velocity_head,
                name="overtaking_10mps",
                frame_id=ref.frame_id,
                stamp_ns=ref.stamp_ns,
            )
    except (ImportError, RmsError) as exc:
        print(f"# bag not usable ({exc}); using the generated manoeuvre", file=sys.stderr)
    return generated_double_lane_change()


def repeated(reference: MotionReference, times: int, name: str) -> MotionReference:
    """The reference played ``times`` times in a row (one shared sample at each joint)."""
    f = [reference.specific_force_head] + [reference.specific_force_head[1:]] * (times - 1)
    w = [reference.angular_velocity_head] + [reference.angular_velocity_head[1:]] * (times - 1)
    return MotionReference(np.concatenate(f), np.concatenate(w), name=name)


def _runs(
    args: argparse.Namespace, base: MotionReference
) -> list[tuple[str, MotionReference, PlannerOptions]]:
    solvers = [args.solver] if args.solver else ["fatrop", "ipopt"]
    discs = [args.discretisation] if args.discretisation else ["full", "bspline"]
    cases = [args.case] if args.case else list(CASES)
    if args.quick:
        cases = ["overtaking_10mps"]
    runs: list[tuple[str, MotionReference, PlannerOptions]] = []
    unsupported: list[tuple[str, str, str]] = []
    fixed = {"alpha": 0.3, "beta": 0.3, "gamma": 0.8}
    if "overtaking_10mps" in cases:
        for disc in discs:
            for solver in solvers:
                if disc == "bspline" and solver == "fatrop":
                    unsupported.append((base.name, solver, "bspline_k21"))
                    continue
                opts = PlannerOptions(**fixed, solver=solver, discretisation=disc, bspline_knots=21)
                runs.append((base.name, base, opts))
    if "tuned" in cases:
        for solver in solvers:
            opts = PlannerOptions(
                alpha=0.5,
                beta=0.5,
                gamma=0.2,
                tune_alpha_beta=True,
                optimise_start=True,
                solver=solver,
            )
            runs.append(("tuned", base, opts))
    if "horizon" in cases:
        for times in (1, 2, 4):
            ref = repeated(base, times, f"horizon_{12 * times}s")
            for solver in solvers:
                runs.append((ref.name, ref, PlannerOptions(**fixed, solver=solver)))
    for case, solver, disc in unsupported:
        print(
            json.dumps(
                {
                    "case": case,
                    "solver": solver,
                    "discretisation": disc,
                    "status": "unsupported: FATROP needs the stage structure of 'full'",
                }
            ),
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
    parser.add_argument("--solver", choices=("fatrop", "ipopt"), help="only this solver")
    parser.add_argument("--discretisation", choices=("full", "bspline"), help="only this one")
    parser.add_argument("--quick", action="store_true", help="only the overtaking case")
    args = parser.parse_args(argv)

    from rms_planner.planner import clear_caches, plan  # noqa: PLC0415
    from rms_planner.robot import load_robot  # noqa: PLC0415

    robot = load_robot()
    base = overtaking_reference()
    ok = True
    for case, ref, opts in _runs(args, base):
        clear_caches()  # setup times of a first plan (the compiled library stays cached)
        result = plan(ref, opts, robot=robot)
        line = result.summary()
        line["case"] = case
        line["horizon_s"] = round(ref.duration_s, 3)
        print(json.dumps(line), flush=True)
        ok = ok and result.success
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
