"""Receding-horizon planning (issue 23): every window feasible and at rest at its end, the
applied trajectory within every limit (the jerk too) by the independent check, the
previews, the real-time iteration, ``planning: receding`` for ``plan``, and bad input
refused before anything is solved."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _optimiser_helpers import lateral_pulse_reference, real_robot
from rms_common.constants import KUKA_PERIOD_S as DT
from rms_planner.apps.compare import run as compare_run
from rms_planner.apps.compare.mpc import mpc_methods
from rms_planner.apps.compare.run import main as compare_main
from rms_planner.errors import OptionsError
from rms_planner.judge.verify import verify_trajectory
from rms_planner.ocp.problem import JointLimits
from rms_planner.ocp.stage import StageLayout
from rms_planner.offline import planner, receding, receding_windows
from rms_planner.offline.horizon import shortest_window_s
from rms_planner.offline.options import PlannerOptions
from rms_planner.offline.receding import RecedingSettings, WindowModel, run_receding
from rms_planner.reference.preprocess import prepare_reference


@pytest.fixture(scope="module")
def robot():
    return real_robot()


@pytest.fixture(scope="module")
def ride():
    return lateral_pulse_reference(2.0, peak_lateral_m_s2=1.0, peak_yaw_rad_s=0.25)


@pytest.fixture(scope="module")
def model(robot) -> WindowModel:
    layout = StageLayout(tuned=False, n_filter=0, n_rate=1, jerk=True)
    library = planner._library(robot, layout, None)
    return WindowModel(library, JointLimits.from_robot(robot), None, 0.3, 0.3, 0.8)


def _run(ride, robot, model, **settings) -> receding.RecedingRun:
    values = {"window_s": 0.6, "step_s": 3 * DT, **settings}
    return run_receding(prepare_reference(ride), robot.q_start, model, RecedingSettings(**values))


def _check_limits(robot, run: receding.RecedingRun) -> None:
    report = verify_trajectory(
        robot,
        DT,
        run.q,
        run.qd,
        run.qdd,
        require_start_at_rest=True,
        require_end_at_rest=True,
        acceleration_profile="linear",
        check_jerk=True,
    )
    assert report.n_violations == 0, report.violations_by_kind
    jerk = np.diff(run.qdd, axis=0) / DT
    assert np.all(np.abs(jerk) <= robot.qddd_max * (1 + 1e-9))


@pytest.fixture(scope="module")
def oracle(ride, robot, model):
    return _run(ride, robot, model, preview="oracle", mode="converged")


def test_every_window_ends_at_rest_and_the_applied_motion_keeps_every_limit(
    robot, ride, oracle
) -> None:
    n = ride.n_samples
    w, m = oracle.window_samples, oracle.step_samples
    assert (w, m) == (51, 3)
    assert oracle.n_windows == int(np.ceil((n - w) / m)) + 1
    assert np.all(oracle.end_rest <= 1e-6), oracle.end_rest.max()
    assert np.all(oracle.infeasibility <= receding.FEASIBILITY_TOLERANCE)
    assert oracle.feasible and np.all(oracle.converged)
    _check_limits(robot, oracle)
    assert np.any(np.abs(oracle.qd) > 1e-3)  # it moved


def test_real_time_iteration_is_one_newton_step_per_control_step_and_feasible(
    robot, ride, model, oracle
) -> None:
    rti = _run(ride, robot, model, preview="oracle", mode="rti")
    assert rti.feasible
    one = rti.iterations == 1
    # the first window (the iteration's start) and the last (the rest of the ride) are
    # solved to the tolerance, every other control step is one step (or a fallback)
    assert rti.iterations[0] > 1 and rti.converged[0] and rti.converged[-1]
    assert one.sum() == rti.n_windows - 2 - rti.fallbacks
    assert not np.any(rti.converged[one])
    assert rti.fallbacks == 0 and rti.zero_steps == 0
    _check_limits(robot, rti)
    # one step per control step cues (below standing still) but lags the converged
    # receding plan (here 36 % above it)
    n = ride.n_samples
    still = np.zeros((3, n, 7))
    still[0] = robot.q_start
    standstill = receding._objective(prepare_reference(ride), None, model, still)
    assert oracle.objective < rti.objective < min(1.5 * oracle.objective, standstill)


def test_hold_preview_sees_the_current_sample_and_stays_feasible(robot, ride, model) -> None:
    prep = prepare_reference(ride)
    windows = receding_windows.Windows(prep, None, model, "hold")
    state = (robot.q_start, np.zeros(7), np.zeros(7))
    data = windows.data(40, 51, state, None)
    assert np.all(data.prep.specific_force_head == prep.specific_force_head[40])
    assert data.rate_applies is not None and np.all(data.rate_applies)
    held = _run(ride, robot, model, preview="hold", mode="converged")
    assert held.feasible
    _check_limits(robot, held)


def test_a_window_started_in_motion_starts_from_that_state(robot, ride, model) -> None:
    prep = prepare_reference(ride)
    windows = receding_windows.Windows(prep, None, model, "oracle")
    qd0 = np.full(7, 0.01)
    qdd0 = np.full(7, -0.02)
    nlp = windows.nlp(windows.data(10, 51, (robot.q_start, qd0, qdd0), None))
    rows = nlp.start_motion_rows
    assert rows is not None and rows.size == 14
    assert np.array_equal(nlp.lbg[rows], np.concatenate([qd0, qdd0]))
    assert np.array_equal(nlp.ubg[rows], nlp.lbg[rows])


def test_one_window_over_the_whole_ride_is_the_full_plan(robot, ride) -> None:
    full = planner.plan(ride, PlannerOptions(solver="riccati"), robot=robot)
    options = PlannerOptions(planning="receding", receding_window_s=5.0, receding_step_s=1.0)
    one = planner.plan(ride, options, robot=robot)
    assert one.success and one.violations == 0
    assert one.iterations > 0 and one.discretisation == "receding_5s"
    assert one.cost == pytest.approx(full.cost, rel=1e-3)


def test_the_windows_are_solved_with_the_plans_certificate(robot, ride) -> None:
    # the certificate moves this small-cost plan (7.9e-5 -> 6.2e-5); one window over the
    # whole ride solved with it is the full plan solved with it
    window = {"planning": "receding", "receding_window_s": 5.0, "receding_step_s": 1.0}
    full = planner.plan(ride, PlannerOptions(solver="riccati", optimality_gap=1.0), robot=robot)
    one = planner.plan(ride, PlannerOptions(optimality_gap=1.0, **window), robot=robot)
    without = planner.plan(ride, PlannerOptions(optimality_gap=0.0, **window), robot=robot)
    assert one.cost == pytest.approx(full.cost, rel=1e-4)
    assert one.iterations == full.iterations > without.iterations
    assert one.cost < 0.9 * without.cost


def test_planning_receding_is_one_verified_plan_no_better_than_the_optimum(robot, ride) -> None:
    full = planner.plan(ride, PlannerOptions(solver="riccati"), robot=robot)
    options = PlannerOptions(planning="receding", receding_window_s=1.0, receding_step_s=0.5)
    result = planner.plan(ride, options, robot=robot)
    assert result.success, result.status
    assert result.violations == 0
    assert result.verification.start_at_rest and result.verification.end_at_rest
    assert result.n_samples == ride.n_samples
    assert result.n_nlp_variables == (round(1.0 / DT)) * 28 + 21  # one window, not the ride
    assert result.cost >= full.cost * (1 - 1e-6)
    assert result.cost < result.standstill_cost
    assert result.solver_drift < 1e-9
    assert result.objective == pytest.approx(result.cost, rel=1e-6)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"receding_window_s": 0.3}, "receding_window_s: .*shorter than the time to stop"),
        ({"receding_window_s": 1.0, "receding_step_s": 1.5}, "receding_step_s: .*longer"),
        ({"planning": "sliding"}, "planning: unknown"),
        ({"discretisation": "bspline", "solver": "ipopt"}, "planning: 'receding' needs disc"),
        ({"tune_alpha_beta": True}, "planning: 'receding' needs alpha, beta"),
    ],
)
def test_bad_receding_options_name_the_option_before_solving(
    robot, ride, monkeypatch, change: dict, match: str
) -> None:
    def no_solve(*_args: object, **_kwargs: object) -> None:
        raise AssertionError("solved before the options were checked")

    monkeypatch.setattr(receding, "solve_nlp", no_solve)
    options = dataclasses.replace(PlannerOptions(planning="receding"), **change)
    with pytest.raises(OptionsError, match=match):
        planner.plan(ride, options, robot=robot)


@pytest.mark.parametrize(
    ("settings", "match"),
    [
        ({"window_s": 0.4, "step_s": DT}, "window_s: .*shorter"),
        ({"window_s": 1.0, "step_s": 2.0}, "step_s: .*longer than the window"),
        ({"window_s": 1.0, "step_s": DT, "preview": "crystal_ball"}, "preview: unknown"),
        ({"window_s": 1.0, "step_s": DT, "mode": "sqp"}, "mode: unknown"),
    ],
)
def test_bad_settings_are_refused_before_solving(
    ride, model, monkeypatch, settings: dict, match: str
) -> None:
    def no_solve(*_args: object, **_kwargs: object) -> None:
        raise AssertionError("solved before the settings were checked")

    monkeypatch.setattr(receding, "solve_nlp", no_solve)
    with pytest.raises(OptionsError, match=match):
        run_receding(prepare_reference(ride), np.zeros(7), model, RecedingSettings(**settings))


def test_the_shortest_window_is_the_time_to_stop_from_full_acceleration(robot) -> None:
    a, j = robot.qdd_max, robot.qddd_max
    t = shortest_window_s(a, j)
    assert t == pytest.approx((1 + np.sqrt(2)) * np.max(a / j))
    # by simulation: ramp the acceleration down at -J, then a jerk-limited triangle stop
    i = int(np.argmax(a / j))
    v = a[i] ** 2 / (2 * j[i])
    assert t == pytest.approx(a[i] / j[i] + 2 * np.sqrt(v / j[i]))


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--mpc-windows", "0.3"], "--mpc-windows (mpc_oracle_0.3s): a window of 0.3 s"),
        (["--mpc-windows", "1", "--mpc-step", "2"], "--mpc-step: a step of 2 s is longer"),
        (["--methods", "online,mpc_crystal_1s"], "preview: unknown value 'crystal'"),
        (["--mpc-mode", "sqp"], "--mpc-mode: unknown value 'sqp'"),
    ],
)
def test_compare_refuses_bad_mpc_settings_before_running(
    tmp_path, capsys, args: list, match: str
) -> None:
    code = compare_main([*args, "--out", str(tmp_path / "out")])
    assert code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_mpc_rows_are_named_by_preview_and_window_after_online() -> None:
    assert mpc_methods((1.0, 3.0)) == (
        "mpc_oracle_1s",
        "mpc_hold_1s",
        "mpc_oracle_3s",
        "mpc_hold_3s",
    )
    assert compare_run.METHODS[:3] == ("standstill", "online", "mpc_oracle_1s")
    assert compare_run._ordered(("offline_full", "mpc_hold_2.5s", "online")) == [
        "online",
        "mpc_hold_2.5s",
        "offline_full",
    ]


def test_vestibular_cost_windows_carry_the_vestibular_state(robot, ride) -> None:
    full = planner.plan(ride, PlannerOptions(cost="vestibular"), robot=robot)
    one = planner.plan(
        ride,
        PlannerOptions(
            cost="vestibular", planning="receding", receding_window_s=5.0, receding_step_s=0.5
        ),
        robot=robot,
    )
    assert one.cost == pytest.approx(full.cost, rel=1e-9)
    options = PlannerOptions(
        cost="vestibular", planning="receding", receding_window_s=1.0, receding_step_s=0.5
    )
    result = planner.plan(ride, options, robot=robot)
    assert result.success and result.violations == 0
    assert result.cost >= full.cost * (1 - 1e-6)
    # the full-horizon objective at the applied motion (the vestibular states carried from
    # window to window) is the independent evaluation's vestibular cost
    assert result.objective == pytest.approx(result.cost, rel=1e-9)
