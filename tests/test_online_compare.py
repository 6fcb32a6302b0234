"""The comparison report on a short synthetic bag: files, keys and independent numbers."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from _by_hand import perceive_by_hand, thesis_cost_by_hand
from _online_helpers import G, lane_change
from rms_common.constants import KUKA_PERIOD_S
from rms_planner.apps.compare.run import METHODS, main
from rms_planner.judge.cost import standstill
from rms_planner.offline.options import PlannerOptions
from rms_planner.online import load_online_config
from rms_planner.perception import AXES, perception_set
from rms_planner.reference.io import write_reference_bag
from rms_planner.reference.model import MotionReference
from rms_planner.reference.preprocess import prepare_reference

REQUIRED_KEYS = {
    "case",
    "method",
    "cost",
    "terms",
    "rmse",
    "correlation",
    "peak_limit_use",
    "violations",
    "compute_time_s",
    "vestibular_cost",
    "perception",
}


def _short_reference() -> MotionReference:
    """1.2 s of a lane change's first swing (short horizon: a cheap offline problem)."""
    full = lane_change(18.0)
    k0 = int(0.9 / KUKA_PERIOD_S)
    sl = slice(k0, k0 + 100)
    return MotionReference(
        full.specific_force_head[sl], full.angular_velocity_head[sl], name="short"
    )


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("compare")
    bag = write_reference_bag(root / "short_swing", _short_reference())
    out = root / "out"
    code = main(["--bag", str(bag), "--out", str(out), "--max-iterations", "15"])
    assert code == 0
    return out


def test_writes_markdown_png_and_json(report_dir: Path) -> None:
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    assert "## short_swing" in md
    for method in METHODS:
        assert f"| {method} |" in md
        for suffix in ("", "_perceived"):
            png = report_dir / f"short_swing_{method}{suffix}.png"
            assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (report_dir / "short_swing_overview.png").is_file()
    rows = json.loads((report_dir / "results.json").read_text(encoding="utf-8"))
    assert [r["method"] for r in rows] == list(METHODS)
    for row in rows:
        assert row.keys() >= REQUIRED_KEYS
        assert row["case"] == "short_swing"
        assert row["error"] is None, row["error"]
        assert set(row["terms"]) == {"a_abs", "a_dir", "w_abs", "w_dir", "tuning"}
        for key in ("rmse", "correlation"):
            assert len(row[key]["specific_force"]) == 3
            assert len(row[key]["angular_velocity"]) == 3
        assert len(row["peak_limit_use"]["acceleration"]) == 7
        assert isinstance(row["violations"], int)
        assert row["compute_time_s"] >= 0.0
        perception = row["perception"]
        assert perception["parameter_set"] == "reid_nahon_1985"
        assert set(perception["perceived"]) == set(perception["raw"]) == set(AXES)
        assert set(perception["perceived_error_per_axis"]) == set(AXES)
        assert row["vestibular_cost"] >= 0.0
        if row["method"] != "offline_full_tuned":
            assert row["weights"] == {"alpha": 0.3, "beta": 0.3, "gamma": 0.8, "tuned": False}
    by_method = {r["method"]: r for r in rows}
    tuned = by_method["offline_full_tuned"]
    assert tuned["weights"]["gamma"] == 0.2 and tuned["weights"]["tuned"] is True
    assert "cost_common_weights" in tuned["extra"]
    assert by_method["offline_full_vestibular"]["extra"]["cost_function"] == "vestibular"
    assert "## Summary (what the occupant perceives)" in md


def test_numbers_come_from_the_independent_evaluation(report_dir: Path) -> None:
    rows = {r["method"]: r for r in json.loads((report_dir / "results.json").read_text())}
    # The standstill row equals the cost module's standstill cost of the bag's reference.
    from rms_planner.reference.io import read_reference

    reference = read_reference(report_dir.parent / "short_swing")
    prepared = prepare_reference(reference)
    still = standstill(
        prepared.specific_force_head,
        prepared.angular_velocity_filtered,
        [0.0, 0.0, G],
        KUKA_PERIOD_S,
        0.3,
        0.3,
        0.8,
    )
    # (q0 is cached to 1e-6 rad, so the occupant is upright to about 1e-6.)
    assert rows["standstill"]["cost"] == pytest.approx(still.total, rel=1e-5)
    # Its terms and its perceived error, recomputed here (tests/_by_hand.py): the
    # occupant feels 1 g upright and no rotation, so perceives nothing.
    n = reference.n_samples
    rest_f, rest_w = np.tile([0.0, 0.0, G], (n, 1)), np.zeros((n, 3))
    terms = thesis_cost_by_hand(
        prepared.specific_force_head,
        prepared.angular_velocity_filtered,
        rest_f,
        rest_w,
        KUKA_PERIOD_S,
        0.3,
        0.3,
        0.8,
    )
    for term in ("a_abs", "a_dir", "w_abs", "w_dir"):
        assert rows["standstill"]["terms"][term] == pytest.approx(terms[term], rel=1e-5), term
    pset = perception_set()
    p_ref = perceive_by_hand(
        pset, prepared.specific_force_head, prepared.angular_velocity_head, KUKA_PERIOD_S
    )
    p_sim = perceive_by_hand(pset, rest_f, rest_w, KUKA_PERIOD_S, initial=[0, 0, G, 0, 0, 0])
    per_axis = np.sqrt(np.mean((p_sim - p_ref) ** 2, axis=0)) / pset.thresholds
    perceived = rows["standstill"]["perception"]
    assert [perceived["perceived_error_per_axis"][a] for a in AXES] == pytest.approx(
        per_axis, rel=1e-4, abs=1e-9
    )
    assert perceived["perceived_error"] == pytest.approx(per_axis.sum(), rel=1e-4)
    assert rows["standstill"]["correlation"]["specific_force"] == [None, None, None]
    # The online planner is safe and better than standing still on this swing; it holds
    # its accelerations for 12 ms (no jerk limit), so its only violations are jerk ones.
    online = rows["online"]
    assert online["extra"]["acceleration_profile"] == "hold"
    assert online["violations"] == online["extra"]["jerk_violations"]
    # The offline plans bound the jerk (here stopped after 15 iterations, not converged).
    for method in ("offline_k21", "offline_k43", "offline_full", "offline_full_vestibular"):
        assert rows[method]["extra"]["acceleration_profile"] == "linear"
    for method in (m for m in METHODS if m.startswith("offline_")):
        extra = rows[method]["extra"]
        assert extra["iterations"] == 15, method
        assert extra["status"].startswith("Maximum_Iterations_Exceeded: "), method
        assert extra["solver_success"] is False, method
    assert rows["online"]["cost"] < rows["standstill"]["cost"]
    assert rows["online"]["extra"]["step_time_mean_s"] > 0.0
    assert rows["online"]["peak_limit_use"]["max"] <= 1.0 + 1e-6
    # The offline rows start in the online planner's fixed start pose.
    q0 = load_online_config().q0
    for method in ("offline_k21", "offline_k43", "offline_full", "offline_full_vestibular"):
        assert np.allclose(rows[method]["extra"]["q0"], q0, atol=1e-9)
    # Standing still gives no false cue.
    assert rows["standstill"]["perception"]["false_cues"]["total_time_s"] == 0.0


def test_a_long_reference_gets_the_long_rows_only_and_says_so(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from rms_planner.apps.compare import run as compare
    from rms_planner.robot.model import load_robot

    monkeypatch.setattr(compare, "LONG_CASE_SAMPLES", 50)
    settings = compare.CompareSettings(
        methods=("standstill", "online", "offline_k21"), long_methods=("standstill", "online")
    )
    rows = compare.run_case("short", _short_reference(), load_robot(), settings)
    by = {r.method: r for r in rows}
    assert by["standstill"].error is None and by["online"].error is None
    assert by["offline_k21"].error.startswith("skipped: 100 samples > 50")


def test_a_long_reference_plans_offline_from_standing_still_with_more_iterations(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A long reference's offline_full starts from the zero signal with up to
    LONG_CASE_MAX_ITERATIONS; a short one from the online solution with the default."""
    from rms_planner.apps.compare import run as compare
    from rms_planner.offline import planner
    from rms_planner.robot.model import load_robot

    seen = []
    real_plan = planner.plan

    def recording_plan(reference, options, **kwargs):
        seen.append(options)
        return real_plan(reference, options, **kwargs)

    monkeypatch.setattr(planner, "plan", recording_plan)
    settings = compare.CompareSettings(
        methods=("standstill", "online", "offline_full"),
        long_methods=("standstill", "online", "offline_full"),
    )
    robot = load_robot()
    compare.run_case("short", _short_reference(), robot, settings)
    assert seen[-1].warm_start == "supplied"
    assert seen[-1].max_iterations == PlannerOptions().max_iterations
    monkeypatch.setattr(compare, "LONG_CASE_SAMPLES", 50)
    rows = compare.run_case("short", _short_reference(), robot, settings)
    assert seen[-1].warm_start == "zero"
    assert seen[-1].max_iterations == compare.LONG_CASE_MAX_ITERATIONS
    assert {r.method: r for r in rows}["offline_full"].violations == 0


def test_the_report_has_the_tuned_weights_beside_the_thesis(report_dir: Path) -> None:
    md = (report_dir / "report.md").read_text(encoding="utf-8")
    assert "## Tuned weights and cost against standstill, beside the thesis" in md
    section = md.split("## Tuned weights and cost against standstill, beside the thesis")[1]
    line = next(x for x in section.splitlines() if x.startswith("| short_swing |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert float(cells[1]) > 0.0 and float(cells[2]) > 0.0  # tuned alpha, beta
    assert cells[5].endswith("%")
