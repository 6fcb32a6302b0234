"""Benchmark of ``planning: receding``: ``python -m rms_planner.apps.bench_receding``.

Plans long rides window by window (:mod:`rms_planner.offline.receding`) and, with
``--full``, the same ride as one full-horizon problem, and prints ONE JSON line per plan
with its cost, time and peak resident memory (issue 23's targets: within 1 % of the
full-horizon cost, no slower than the full solve, at most 1 GB on ``horizon_600s`` and
1.5 GB on a 30-minute ride):

* case ``horizon_600s``: the overtaking at 10 m/s repeated 50 times (10 minutes,
  50 001 samples; ``bench --case horizon_600s``'s reference);
* case ``country_road_30min``: the two-minute ``country_road_120s`` ride repeated 15
  times (30 minutes, 150 001 samples);
* case ``horizon_24s``: the overtaking twice (2 001 samples), the smoke test's case.

Weights alpha = beta = 0.3, gamma = 0.8, the start pose fixed (``bench``'s fixed
setting), ``--objective-scale`` and ``--optimality-gap`` for every plan (full and receding
alike: each window is solved with them). Each line has
``case``, ``planning``, ``window_s``, ``step_s``, ``cost``, ``objective``, ``success``,
``status``, ``violations``, ``iterations``, ``solve_time_s``, ``setup_time_s``,
``wall_time_s`` (the whole ``plan`` call), ``peak_rss_mb`` (sampled every 10 ms during the
plan, :class:`~rms_planner.apps.bench.PeakRss`) and ``max_rss_mb`` (the process's
high-water mark, ``getrusage``); with ``--full`` the full-horizon plan comes last, its
line with ``receding_cost_gaps``: each receding plan's relative cost gap to it, keyed
``"<window>/<step>"``. Each line is printed when its plan ends. Both memory figures are
the whole process's, so a plan's include what the plans before it left cached (their
NLP structures): the first line's are its own, and the receding plans run before the
full one so that none of theirs holds the full plan's NLP. Timings are wall-clock on this
machine.
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from rms_planner.apps.bench import PeakRss, repeated, shipped_reference
from rms_planner.ocp.outcome import ProgressInfo
from rms_planner.offline.options import PlannerOptions
from rms_planner.reference.model import MotionReference
from rms_planner.robot.model import load_robot

RIDES: dict[str, tuple[str, int]] = {
    "horizon_600s": ("overtaking_10mps", 50),
    "country_road_30min": ("country_road_120s", 15),
    "horizon_24s": ("overtaking_10mps", 2),
}
"""Each case's ride: a shipped bag and how often it is repeated (module docstring)."""

CASES: tuple[str, ...] = tuple(RIDES)


def case_reference(case: str) -> MotionReference:
    """The ride of a case (module docstring)."""
    bag, times = RIDES[case]
    return repeated(shipped_reference(bag), times, case)


def _window_done(info: ProgressInfo) -> None:
    """``--progress``: one line per window (receding) or iteration (full) on stderr."""
    print(
        f"  {info.iteration}: objective {info.objective:.6e}, {info.elapsed_s:.1f} s",
        file=sys.stderr,
        flush=True,
    )


def _plan_line(
    case: str, reference: MotionReference, options: PlannerOptions, *, progress: bool = False
) -> dict[str, Any]:
    """Plan once; the line of the module docstring."""
    from rms_planner.offline.planner import plan  # noqa: PLC0415  (casadi: heavy)

    t0 = time.perf_counter()
    with PeakRss() as rss:
        result = plan(
            reference, options, robot=load_robot(), progress=_window_done if progress else None
        )
    wall = time.perf_counter() - t0
    receding = options.planning == "receding"
    return {
        "case": case,
        "planning": options.planning,
        "window_s": options.receding_window_s if receding else None,
        "step_s": options.receding_step_s if receding else None,
        "objective_scale": options.objective_scale,
        "optimality_gap": options.optimality_gap,
        "n_samples": reference.n_samples,
        "cost": float(result.cost),
        "objective": float(result.objective),
        "success": bool(result.success),
        "status": result.status,
        "violations": int(result.violations),
        "iterations": int(result.iterations),
        "solve_time_s": round(float(result.solve_time_s), 2),
        "setup_time_s": round(float(result.setup_time_s), 2),
        "wall_time_s": round(wall, 2),
        "peak_rss_mb": round(rss.peak_bytes / 2**20, 1),
        "max_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; one JSON line per plan on stdout.

    Returns:
        0 if every plan succeeded without violations, 1 otherwise.
    """
    parser = argparse.ArgumentParser(prog="bench_receding", description=__doc__.splitlines()[0])
    parser.add_argument("--case", choices=CASES, default="horizon_600s")
    parser.add_argument("--window", type=float, action="append", help="window, s (repeatable)")
    parser.add_argument("--step", type=float, action="append", help="step, s (one per window)")
    parser.add_argument("--objective-scale", type=float, default=1.0)
    parser.add_argument(
        "--optimality-gap", type=float, default=None, help="the certificate (every plan)"
    )
    parser.add_argument("--full", action="store_true", help="plan the full horizon too (last)")
    parser.add_argument("--progress", action="store_true", help="a line per window on stderr")
    args = parser.parse_args(argv)
    windows = args.window or [60.0]
    steps = args.step or [w / 2.0 for w in windows]
    if len(steps) != len(windows):
        parser.error("--step: one per --window")
    reference = case_reference(args.case)
    base = PlannerOptions(
        alpha=0.3,
        beta=0.3,
        gamma=0.8,
        objective_scale=args.objective_scale,
        optimality_gap=args.optimality_gap,
    )
    lines: list[dict[str, Any]] = []
    for window, step in zip(windows, steps, strict=True):
        options = replace(base, planning="receding", receding_window_s=window, receding_step_s=step)
        lines.append(_plan_line(args.case, reference, options, progress=args.progress))
        print(json.dumps(lines[-1]), flush=True)
    if args.full:
        full = _plan_line(args.case, reference, base, progress=args.progress)
        full["receding_cost_gaps"] = {
            f"{line['window_s']:g}/{line['step_s']:g}": (line["cost"] - full["cost"]) / full["cost"]
            for line in lines
        }
        print(json.dumps(full), flush=True)
        lines.append(full)
    ok = all(line["success"] and line["violations"] == 0 for line in lines)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
