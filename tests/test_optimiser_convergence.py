"""Converged on request: the certificate ``optimality_gap`` (off by default).

On a tiny stage-structured NLP built here whose optimum is known exactly: states x_k,
controls u_k (one each), N = 4 stages, ``x_k+1 = x_k + u_k``, ``x_0 = 1``, minimise
``EPS * (sum (x_k - 2)^2 + sum u_k^2)`` with ``|u_k| <= 0.1``. Every control is at its
upper bound at the optimum (x = 1, 1.1, 1.2, 1.3), the cost is ``2.97 EPS``. With EPS =
1e-8 the absolute tolerances meet a tiny cost: the barrier, not the cost, shapes the point
where they pass (the controls stay far inside their bounds), as on the planner's thesis
cost (1e-5). The certificate rescales the objective (riccati: during the solve; IPOPT: a
warm restart) and both reach the optimum; without it (``optimality_gap=0``) they do not.
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest
from _stage_nlp import stage_nlp
from rms_planner.errors import OptionsError
from rms_planner.ocp.outcome import (
    AUTO_SCALE_MAX,
    RESCALE_MAX,
    RESCALE_OVERSHOOT,
    failing,
    rescale_factor,
    with_unmet,
)
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solve import solve_nlp
from rms_planner.offline.options import PlannerOptions
from rms_planner.offline.validation import validate_options

N = 4
NX, NZ = 1, 2
N_VAR = (N - 1) * NZ + NX
EPS = 1e-8
U_MAX = 0.1
OPTIMUM = EPS * (1.0 + 0.9**2 + 0.8**2 + 0.7**2 + 3 * U_MAX**2)


def _bounded_nlp() -> Nlp:
    """The NLP of the module docstring; variables ``[x0, u0, x1, u1, x2, u2, x3]``."""
    x = ca.MX.sym("x", N_VAR)
    states = [x[NZ * k] for k in range(N)]
    controls = [x[NZ * k + 1] for k in range(N - 1)]
    f = EPS * (ca.sumsqr(ca.vertcat(*states) - 2.0) + ca.sumsqr(ca.vertcat(*controls)))
    g = ca.vertcat(states[0], *[states[k + 1] - states[k] - controls[k] for k in range(N - 1)])
    lbx, ubx = np.full(N_VAR, -np.inf), np.full(N_VAR, np.inf)
    lbx[1::NZ], ubx[1::NZ] = -U_MAX, U_MAX
    rows = np.array([1.0] + [0.0] * (N - 1))
    return stage_nlp(
        x,
        f,
        g,
        sizes=(N, NX, NZ),
        bounds=(lbx, ubx, rows, rows.copy()),
        equality=[True] * N,
        start_row=0,
        label="bounded",
    )


_UNMET = re.compile(r"([a-z ()]+?) ([0-9.]+e[+-][0-9]+) > ([0-9.]+e[+-][0-9]+)")
_TESTS = {
    "dual infeasibility",
    "dual infeasibility (unscaled)",
    "constraint violation",
    "complementarity",
    "complementarity (unscaled)",
    "complementarity (mu)",
}


def _solve(solver: str, **kwargs):
    x0 = np.r_[1.0, np.zeros(N_VAR - 1)]
    return solve_nlp(
        _bounded_nlp(),
        solver,
        x0,
        max_iterations=kwargs.pop("max_iterations", 200),
        tolerance=1e-6,
        **kwargs,
    )


@pytest.mark.parametrize("solver", ["riccati", "ipopt"])
def test_the_certificate_reaches_the_optimum_where_the_absolute_tests_stop_early(solver) -> None:
    early = _solve(solver, optimality_gap=0.0)
    assert early.success, early.status
    assert early.objective > OPTIMUM * 1.3  # the barrier keeps the controls inside
    assert early.barrier_share is not None and early.barrier_share > 1.0
    assert _solve(solver).objective == early.objective  # the default: no certificate
    default = _solve(solver, optimality_gap=1.0)  # share <= 1: every bound active, 3 %
    assert default.success, default.status
    assert OPTIMUM < default.objective < OPTIMUM * 1.05
    assert default.barrier_share is not None and default.barrier_share <= 1.0
    assert default.objective_scale > 100.0  # rescaled
    assert default.iterations > early.iterations
    tight = _solve(solver, optimality_gap=1e-6)
    assert tight.success, tight.status
    assert tight.objective == pytest.approx(OPTIMUM, rel=1e-5)
    assert tight.barrier_share is not None and tight.barrier_share <= 1e-4
    assert tight.objective_scale == pytest.approx(AUTO_SCALE_MAX)  # all of it spent


def test_riccati_and_ipopt_agree_at_a_tight_certificate() -> None:
    a, b = _solve("riccati", optimality_gap=1e-6), _solve("ipopt", optimality_gap=1e-6)
    assert a.objective == pytest.approx(b.objective, rel=1e-6)


def test_an_objective_scale_that_suffices_is_not_rescaled() -> None:
    outcome = _solve("riccati", objective_scale=1.0 / EPS, optimality_gap=1.0)
    assert outcome.success, outcome.status
    assert outcome.objective_scale == 1.0 / EPS
    assert outcome.barrier_share is not None and outcome.barrier_share <= 1.0


@pytest.mark.parametrize("solver", ["riccati", "ipopt"])
def test_no_iterations_left_for_the_certificate_is_not_success(solver) -> None:
    early = _solve(solver, optimality_gap=0.0)
    stopped = _solve(solver, max_iterations=early.iterations, optimality_gap=1.0)
    assert not stopped.success
    # riccati has rescaled (the tests fail in the new units), IPOPT names the certificate
    head, _, tests = stopped.status.partition(": ")
    assert head == "Maximum_Iterations_Exceeded"
    found = _UNMET.findall(tests)
    assert found, stopped.status
    for name, value, bound in found:
        assert name.strip() in _TESTS | {"barrier share of the objective"}, name
        assert float(value) > float(bound), name


@pytest.mark.parametrize("solver", ["riccati", "ipopt"])
def test_a_solve_out_of_iterations_names_the_tests_it_fails(solver) -> None:
    stopped = _solve(solver, max_iterations=2, optimality_gap=0.0)
    assert not stopped.success
    head, _, tests = stopped.status.partition(": ")
    assert head == "Maximum_Iterations_Exceeded"
    found = _UNMET.findall(tests)
    assert found, stopped.status
    names = {name.strip() for name, _, _ in found}
    assert names <= _TESTS, names
    for name, value, bound in found:
        assert float(value) > float(bound), name
    converged = _solve(solver, optimality_gap=0.0)
    assert converged.success
    assert ":" not in converged.status


def test_rescale_factor() -> None:
    assert rescale_factor(0.5, 1.0, 1.0, 1.0) is None  # certified
    assert rescale_factor(190.0, 0.0, 1.0, 1.0) is None  # no certificate
    assert rescale_factor(1.01, 1.0, 1.0, 1.0) == pytest.approx(1.01 * RESCALE_OVERSHOOT)
    assert rescale_factor(0.2, 0.1, 1.0, 1.0) == pytest.approx(2.0 * RESCALE_OVERSHOOT)
    assert rescale_factor(1e9, 1.0, 1.0, 1.0) == RESCALE_MAX
    assert rescale_factor(190.0, 1.0, AUTO_SCALE_MAX, 1.0) is None  # total factor spent
    assert rescale_factor(190.0, 1.0, AUTO_SCALE_MAX, 10.0) == pytest.approx(10.0)  # the rest


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"optimality_gap": -0.1}, r"optimality_gap: need a share in \[0, 1\]"),
        ({"optimality_gap": float("nan")}, r"optimality_gap: need a share"),
        ({"optimality_gap": 2.0}, r"optimality_gap: need a share"),
        ({"optimality_gap": 0.5, "solver": "fatrop"}, r"optimality_gap: FATROP"),
    ],
)
def test_bad_optimality_gap_is_refused_before_anything_is_built(options, match, robot) -> None:
    with pytest.raises(OptionsError, match=match):
        validate_options(PlannerOptions(**options), robot)


@pytest.mark.parametrize("gap", [None, 0.0])
def test_fatrop_takes_the_default_and_no_certificate(gap, robot) -> None:
    validate_options(PlannerOptions(solver="fatrop", optimality_gap=gap), robot)


def test_bench_records_the_optimum_and_reports_the_gap(tmp_path, monkeypatch) -> None:
    from rms_planner.apps import bench_optimum

    monkeypatch.setenv("RMS_CACHE_DIR", str(tmp_path))
    assert bench_optimum.read_optima() == {}
    lines = bench_optimum.record_optima({("a", "full"): {"riccati": 2.0, "ipopt": 1.5}})
    assert lines[0]["best_cost"] == 1.5 and lines[0]["best_solver"] == "ipopt"
    bench_optimum.record_optima({("b", "full"): {"riccati": 4.0}})  # merged, a kept
    assert bench_optimum.read_optima() == {"a/full": 1.5, "b/full": 4.0}
    assert bench_optimum.gap_to_optimum(1.65, 1.5) == pytest.approx(0.1)
    assert bench_optimum.gap_to_optimum(1.65, None) is None
    bench_optimum.optima_path().write_text("not json")
    assert bench_optimum.read_optima() == {}  # recomputed by --case optimum


@pytest.fixture(scope="module")
def robot():
    from rms_planner.robot.model import load_robot

    return load_robot()


def test_the_failing_tests_and_their_text() -> None:
    tests = [("a", float("nan"), 1.0), ("b", 0.5, 1.0), ("c", 2.0, 1.0), ("d", 2.6e-7, 2.5e-7)]
    assert [name for name, _, _ in failing(tests)] == ["a", "c", "d"]  # NaN fails
    text = with_unmet("Maximum_Iterations_Exceeded", failing(tests))
    assert text == (
        "Maximum_Iterations_Exceeded: a nan > 1.00e+00; c 2.00e+00 > 1.00e+00; "
        "d 2.60e-07 > 2.50e-07"
    )
    assert with_unmet("Solve_Succeeded", []) == "Solve_Succeeded"
