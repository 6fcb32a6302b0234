"""The optimiser comparison's objective and methods on a short reference (no Ray)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from _by_hand import thesis_cost_by_hand
from _pipeline_helpers import short_reference, write_reference_csv
from rms_planner.apps.study.optimisers import ALGORITHMS, SplineObjective, run_optimiser
from rms_planner.errors import StudyError
from rms_planner.judge.verify import perceived_motion
from rms_planner.online import plan_online
from rms_planner.reference.io import read_reference
from rms_planner.reference.preprocess import prepare_reference
from rms_planner.robot.model import load_robot


@pytest.fixture(scope="module")
def short_csv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("optimiser_ref")
    return write_reference_csv(folder / "short.csv", short_reference(1.2, lateral_mps2=1.5))


@pytest.fixture(scope="module")
def objective(short_csv: Path) -> SplineObjective:
    return SplineObjective(str(short_csv), 6, "zero", alpha=0.3, beta=0.3, gamma=0.8)


def _spec(path: Path, algorithm: str, budget: int = 60) -> dict:
    return {
        "reference": str(path),
        "knots": 6,
        "start": "zero",
        "alpha": 0.3,
        "beta": 0.3,
        "gamma": 0.8,
        "algorithm": algorithm,
        "max_evaluations": budget,
        "seed": 1,
    }


def test_every_coefficient_vector_starts_and_ends_at_rest(objective: SplineObjective) -> None:
    rng = np.random.default_rng(0)
    for _ in range(3):
        y = rng.normal(0.0, 0.3, objective.n_var) * objective.bound
        q, qd, qdd = objective.trajectory(y)
        np.testing.assert_allclose(q[0], objective.problem.q_start)
        np.testing.assert_allclose(qd[0], 0.0, atol=1e-12)
        np.testing.assert_allclose(qd[-1], 0.0, atol=1e-9)
        np.testing.assert_allclose(qdd[[0, -1]], 0.0, atol=1e-12)


def test_the_zero_signal_is_feasible_and_the_penalty_grows_with_violations(
    objective: SplineObjective,
) -> None:
    zero = np.zeros(objective.n_var)
    assert objective.penalty(objective.x_of(zero)) == pytest.approx(0.0, abs=1e-18)
    assert objective(zero) == pytest.approx(objective.cost_start)
    big = np.full(objective.n_var, 1.0) * objective.bound  # full acceleration, one way
    assert objective.penalty(objective.x_of(big)) > 0.0
    assert objective(big) > objective.cost(big)


def test_the_objective_is_the_independent_cost(objective: SplineObjective) -> None:
    y = np.random.default_rng(1).normal(0.0, 0.02, objective.n_var) * objective.bound
    result = objective.evaluate(y, status="test", iterations=0)
    assert result.cost == pytest.approx(objective.cost(y), rel=1e-6)


@pytest.mark.parametrize("algorithm", [a for a in ALGORITHMS if a != "ipopt"])
def test_each_black_box_method_spends_its_budget_and_improves(
    short_csv: Path, algorithm: str
) -> None:
    """60 evaluations from the zero signal: every method lowers the cost by more than 5 %
    (measured: 16-46 %) and stays feasible, so its penalised objective is its cost."""
    row = run_optimiser(_spec(short_csv, algorithm))
    assert row["algorithm"] == algorithm
    assert row["evaluations"] == 60
    assert row["cost"] < 0.95 * row["start_cost"]
    assert row["change_pct"] < -5.0
    assert row["violations"] == 0
    assert row["penalised"] == pytest.approx(row["cost"], rel=1e-9)
    assert row["status"] == "ok"


def test_ipopt_out_of_iterations_is_not_converged(short_csv: Path) -> None:
    """IPOPT's budget is its iteration limit; its evaluations are counted, not capped."""
    row = run_optimiser(_spec(short_csv, "ipopt", budget=3))
    assert row["iterations"] == 3
    assert row["evaluations"] >= 3
    assert row["solver_status"].startswith("Maximum_Iterations_Exceeded: ")
    assert row["status"] == "not_converged"


def test_ipopt_beats_the_black_box_methods(short_csv: Path) -> None:
    ipopt = run_optimiser(_spec(short_csv, "ipopt", budget=500))
    nelder = run_optimiser(_spec(short_csv, "nelder_mead"))
    assert ipopt["violations"] == 0
    assert ipopt["solver_status"] == "Solve_Succeeded"
    assert ipopt["status"] == "ok"
    assert ipopt["cost"] < nelder["cost"]
    assert ipopt["change_pct"] < -50.0


def test_the_online_start_rows(short_csv: Path) -> None:
    spec = {**_spec(short_csv, "online_exact"), "start": "online_k21", "knots": 6}
    exact = run_optimiser(spec)
    fitted = run_optimiser({**spec, "algorithm": "start"})
    assert exact["cost"] > 0.0 and fitted["cost"] > 0.0
    assert fitted["start_cost"] == pytest.approx(fitted["cost"], rel=1e-6)
    # The exact row is the online planner's own trajectory (not its k = 21 fit), judged
    # by the thesis cost summed here sample by sample.
    reference = read_reference(short_csv)
    online = plan_online(reference, load_robot())
    prep = prepare_reference(reference)
    f, w = perceived_motion(load_robot(), online.q, online.qd, online.qdd)
    by_hand = thesis_cost_by_hand(
        prep.specific_force_head, prep.angular_velocity_filtered, f, w, prep.dt_s, 0.3, 0.3, 0.8
    )
    assert exact["cost"] == pytest.approx(by_hand["total"], rel=1e-9)
    assert exact["cost"] != pytest.approx(fitted["cost"], rel=1e-3)


def test_an_unknown_algorithm_is_refused(short_csv: Path) -> None:
    with pytest.raises(StudyError, match="unknown 'simplex'"):
        run_optimiser(_spec(short_csv, "simplex"))


def test_the_pattern_search_is_reproducible_for_a_seed(short_csv: Path) -> None:
    first = run_optimiser(_spec(short_csv, "pattern_search"))
    second = run_optimiser(_spec(short_csv, "pattern_search"))
    assert first["cost"] == second["cost"]
