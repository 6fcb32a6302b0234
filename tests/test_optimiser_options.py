"""Options validation: one good set, then one broken field per case, before any solve."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from _optimiser_helpers import lateral_pulse_reference, real_robot
from rms_planner.errors import MotionReferenceError, OptionsError
from rms_planner.offline import planner
from rms_planner.offline.options import PlannerOptions
from rms_planner.offline.validation import validate_options
from rms_planner.reference.model import MotionReference


@pytest.fixture(scope="module")
def robot():
    return real_robot()


def test_default_options_are_valid(robot) -> None:
    validate_options(PlannerOptions(), robot)


BAD_OPTIONS = [
    ("alpha", {"alpha": 0.0}),
    ("alpha", {"alpha": 1.0}),
    ("beta", {"beta": -0.1}),
    ("beta", {"beta": float("nan")}),
    ("gamma", {"gamma": 1.5}),
    ("discretisation", {"discretisation": "collocation"}),
    ("bspline_knots", {"bspline_knots": 0}),
    ("solver", {"solver": "snopt"}),
    ("solver", {"solver": "fatrop", "discretisation": "bspline"}),
    ("solver: 'riccati' needs", {"solver": "riccati", "discretisation": "bspline"}),
    ("max_iterations", {"max_iterations": 0}),
    ("max_time_s", {"max_time_s": -1.0}),
    ("max_time_s", {"max_time_s": 5.0, "solver": "fatrop"}),
    ("tolerance", {"tolerance": 0.0}),
    ("objective_scale", {"objective_scale": 0.0}),
    ("objective_scale", {"objective_scale": float("inf")}),
    ("objective_scale: FATROP", {"objective_scale": 1e3, "solver": "fatrop"}),
    ("inertia_scaling: unknown scaling 'diagonal'", {"inertia_scaling": "diagonal"}),
    (
        "inertia_scaling: 'curvature' is riccati's.*ipopt",
        {"inertia_scaling": "curvature", "solver": "ipopt"},
    ),
    (
        "inertia_scaling: 'curvature' is riccati's.*ipopt",
        {"inertia_scaling": "curvature", "discretisation": "bspline"},
    ),
    ("start_configuration", {"start_configuration": (0.0, -1.0, 0.5)}),
    ("start_configuration", {"start_configuration": (0.0, -1.2, 0.7, 0.0, 0.5, 0.0, -1.0)}),
    ("start_configuration", {"start_configuration": (0.0, -1.2, 0.7, 0.0, float("inf"), 0.0, -5)}),
    ("warm_start", {"warm_start": "random"}),
    ("warm_start_trajectory", {"warm_start": "supplied"}),
    (
        "warm_start_trajectory.q",
        {"warm_start": "supplied", "warm_start_trajectory": (np.zeros((5, 6)),) * 3},
    ),
    ("cost", {"cost": "perceived"}),
    ("cost: 'vestibular' has no alpha, beta", {"cost": "vestibular", "tune_alpha_beta": True}),
    ("rate_bound", {"rate_bound": "per_axis"}),
    (
        "perception_set: .*'young_1969' is unknown.*reid_nahon_1985",
        {"perception_set": "young_1969"},
    ),
    ("delay_window_s", {"delay_window_s": 0.0}),
    ("delay_window_s", {"delay_window_s": "soon"}),
    ("delay_window_s: a window of 1.0 s .* the reference has [56] ", {"delay_window_s": 1.0}),
]


@pytest.mark.parametrize(("field", "change"), BAD_OPTIONS)
def test_bad_option_names_the_field(robot, field: str, change: dict) -> None:
    options = dataclasses.replace(PlannerOptions(), **change)
    with pytest.raises(OptionsError, match=field):
        validate_options(options, robot, n_samples=5)


@pytest.mark.parametrize(("field", "change"), BAD_OPTIONS)
def test_plan_rejects_bad_options_before_solving(
    robot,
    monkeypatch: pytest.MonkeyPatch,
    field: str,
    change: dict,
) -> None:
    def must_not_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("the solver ran although the options are invalid")

    monkeypatch.setattr(planner, "solve_nlp", must_not_run)
    options = dataclasses.replace(PlannerOptions(), **change)
    with pytest.raises(OptionsError, match=field):
        planner.plan(lateral_pulse_reference(0.06), options, robot=robot)


def test_supplied_warm_start_with_wrong_length_is_rejected(robot) -> None:
    ref = lateral_pulse_reference(0.06)
    traj = (np.zeros((ref.n_samples + 1, 7)),) * 3
    options = PlannerOptions(warm_start="supplied", warm_start_trajectory=traj)
    with pytest.raises(OptionsError, match=r"warm_start_trajectory.q: expected 6 samples"):
        planner.plan(ref, options, robot=robot)


def test_plan_rejects_a_non_reference(robot) -> None:
    with pytest.raises(MotionReferenceError, match="reference"):
        planner.plan(np.zeros((10, 6)), robot=robot)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("f", "w", "dt", "match"),
    [
        (np.full((4, 3), np.nan), np.zeros((4, 3)), 0.012, "non-finite value at sample 0"),
        (np.zeros((4, 3)), np.zeros((5, 3)), 0.012, "equal lengths"),
        (np.zeros((1, 3)), np.zeros((1, 3)), 0.012, "at least 2 samples"),
        (np.zeros((4, 3)), np.zeros((4, 3)), 0.0, "dt_s"),
        (np.zeros((4, 3)), np.zeros((4, 3)), 0.01, "dt_s"),
    ],
)
def test_bad_reference_is_rejected_before_planning(
    f: np.ndarray, w: np.ndarray, dt: float, match: str
) -> None:
    with pytest.raises(MotionReferenceError, match=match):
        MotionReference(f, w, dt_s=dt)


SHORT = 0.03
"""Delay window of the fidelity metrics that fits the 0.06 s references of these tests."""


def test_online_warm_start_uses_the_provider(robot) -> None:
    ref = lateral_pulse_reference(0.06)
    calls = []

    def provider(reference: MotionReference, model: object) -> tuple:
        calls.append(reference.n_samples)
        n = reference.n_samples
        return np.tile(model.q_start, (n, 1)), np.zeros((n, 7)), np.zeros((n, 7))

    options = PlannerOptions(
        solver="ipopt", warm_start="online", warm_start_provider=provider, delay_window_s=SHORT
    )
    result = planner.plan(ref, options, robot=robot)
    assert calls == [ref.n_samples]
    assert result.solver_success


def test_online_warm_start_without_start_pose_starts_where_it_starts(robot) -> None:
    ref = lateral_pulse_reference(0.06)
    q_first = np.array(robot.q_start) + np.array([0.05, 0.02, -0.03, 0.0, 0.04, 0.0, 0.3])

    def provider(reference: MotionReference, _model: object) -> tuple:
        n = reference.n_samples
        return np.tile(q_first, (n, 1)), np.zeros((n, 7)), np.zeros((n, 7))

    options = PlannerOptions(
        solver="ipopt", warm_start="online", warm_start_provider=provider, delay_window_s=SHORT
    )
    result = planner.plan(ref, options, robot=robot)
    np.testing.assert_allclose(result.q0, q_first, atol=1e-9)


def test_online_warm_start_outside_the_limits_names_the_joint(robot) -> None:
    ref = lateral_pulse_reference(0.06)
    q_bad = np.array(robot.q_start)
    q_bad[6] = -1.0  # the rail ends at -2.5 m

    def provider(reference: MotionReference, _model: object) -> tuple:
        n = reference.n_samples
        return np.tile(q_bad, (n, 1)), np.zeros((n, 7)), np.zeros((n, 7))

    options = PlannerOptions(
        solver="ipopt", warm_start="online", warm_start_provider=provider, delay_window_s=SHORT
    )
    with pytest.raises(OptionsError, match=r"warm_start: .*joint_e1 = -1\.0 is outside"):
        planner.plan(ref, options, robot=robot)
