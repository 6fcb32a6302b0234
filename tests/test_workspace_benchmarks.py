"""Smoke runs of the benchmarks the README's figures come from, each on its smallest case.

``bench`` (planner), ``bench_timing`` (playback at 12 ms) and ``study.benchmark`` (the
sweep's Ray speed-up) run as the commands they are; each must exit 0 and print JSON
lines with the keys its docstring names. Timings are printed, never asserted.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from _pipeline_helpers import PERIOD_S, short_reference, write_reference_csv

REPO_ROOT = Path(__file__).resolve().parents[1]

BENCH_KEYS = {
    "case", "solver", "discretisation", "n_variables", "iterations", "status",
    "solve_time_s", "setup_time_s", "peak_rss_mb", "cost", "standstill_cost", "violations",
    "gap_to_optimum",
}  # fmt: skip
"""What every ``bench`` line holds (its module docstring)."""


def _json_lines(module: str, *args: str, timeout_s: float = 600.0) -> list[dict]:
    """Run ``python -m module args``; its stdout lines, each parsed as JSON (all must be)."""
    proc = subprocess.run(
        [sys.executable, "-m", module, *args],
        cwd=REPO_ROOT,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    assert lines, proc.stderr[-2000:]
    return [json.loads(line) for line in lines]


def test_bench_on_its_smallest_case_prints_one_line_per_run() -> None:
    """Overtaking 10 m/s, full resolution, riccati: the plan and the cached repeat."""
    lines = _json_lines(
        "rms_planner.apps.bench",
        "--case", "overtaking_10mps", "--solver", "riccati", "--discretisation", "full",
    )  # fmt: skip
    assert [line["case"] for line in lines] == ["overtaking_10mps", "overtaking_10mps_cached"]
    for line in lines:
        assert line.keys() >= BENCH_KEYS, BENCH_KEYS - line.keys()
        assert (line["solver"], line["discretisation"]) == ("riccati", "full")
        assert line["status"] == "Solve_Succeeded"
        assert line["success"] is True
        assert line["violations"] == 0
        assert line["horizon_s"] == pytest.approx(12.0)
        assert 0.0 < line["cost"] < line["standstill_cost"]
        assert line["peak_rss_mb"] > 0.0
    first, cached = lines
    assert cached["cost"] == first["cost"]  # the same plan, only its set-up cached
    assert cached["iterations"] == first["iterations"]


def test_bench_agreement_lines_compare_riccati_with_ipopt() -> None:
    from rms_planner.apps.bench import agreement

    lines = agreement(
        {("a", "full"): {"riccati": 3.0, "ipopt": 2.0}, ("b", "full"): {"ipopt": 1.0}}
    )
    assert len(lines) == 1
    (line,) = [json.loads(json.dumps(x)) for x in lines]
    assert line["case"] == "a"
    assert line["relative_difference"] == pytest.approx(0.5)
    assert (line["cost_riccati"], line["cost_ipopt"]) == (3.0, 2.0)


def test_bench_timing_on_a_short_trajectory_plays_it_to_the_end() -> None:
    """8.4 s (701 samples): about the shortest its trajectory passes the playback's checks
    (it starts from rest with the acceleration ``0.05 (2 pi / T)^2``, a jerk step)."""
    duration_s = 8.4
    (line,) = _json_lines("rms_playback.apps.bench_timing", "--duration", str(duration_s))
    keys = {"duration_s", "load", "record", "realtime_priority", "executor",
            "gil_switch_interval_us", "ticks", "period_mean_ms", "jitter_p99_ms",
            "jitter_max_ms", "missed_deadlines", "reason"}  # fmt: skip
    assert line.keys() == keys
    assert line["reason"] == "completed", line["reason"]
    # every sample played; its last acceleration (as its first) is not 0: a few more
    # cycles bring it to rest within the jerk limits
    n_points = round(duration_s / PERIOD_S) + 1
    assert n_points <= line["ticks"] < n_points + 10
    assert line["period_mean_ms"] > 0.0
    assert line["jitter_max_ms"] >= line["jitter_p99_ms"] >= 0.0


def test_study_benchmark_on_one_plan_runs_serial_and_on_ray_alike(tmp_path: Path) -> None:
    csv = write_reference_csv(tmp_path / "short.csv", short_reference(1.2))
    (line,) = _json_lines(
        "rms_planner.apps.study.benchmark",
        "--scenario", str(csv), "--gamma", "0.8", "--multistart", "0",
    )  # fmt: skip
    keys = {"case", "plans", "ray", "serial_wall_s", "ray_wall_s", "ratio",
            "max_rel_cost_difference", "nodes"}  # fmt: skip
    assert line.keys() == keys
    assert line["case"] == "study_sweep"
    assert line["plans"] == 1
    assert line["ray"] == "local"
    assert line["max_rel_cost_difference"] <= 1e-9
    assert len(line["nodes"]) == 1
    assert line["serial_wall_s"] > 0.0 and line["ray_wall_s"] > 0.0


def test_bench_receding_plans_the_full_horizon_last_with_each_receding_gap_to_it() -> None:
    lines = _json_lines(
        "rms_planner.apps.bench_receding",
        "--case", "horizon_24s", "--full", "--optimality-gap", "0",
        "--window", "12", "--step", "6", "--window", "12", "--step", "8",
    )  # fmt: skip
    *receding, full = lines
    assert [line["planning"] for line in lines] == ["receding", "receding", "full"]
    assert [(r["window_s"], r["step_s"]) for r in receding] == [(12.0, 6.0), (12.0, 8.0)]
    for line in lines:
        assert line["case"] == "horizon_24s" and line["n_samples"] == 2001
        assert line["optimality_gap"] == 0.0
        assert line["success"] and line["violations"] == 0
        assert line["peak_rss_mb"] > 0.0
    gaps = full["receding_cost_gaps"]
    assert set(gaps) == {"12/6", "12/8"}
    for line in receding:
        key = f"{line['window_s']:g}/{line['step_s']:g}"
        assert gaps[key] == pytest.approx((line["cost"] - full["cost"]) / full["cost"])
