"""The riccati interior point's failure exits, on a tiny stage-structured NLP built here.

The NLP: states x_k, controls u_k (one each), N = 4 stages, ``x_k+1 = x_k + u_k``,
``x_0 = start``, minimise ``curvature * (sum x_k^2 + sum u_k^2)``, no bounds. Built to
fail on purpose, and solved through the public :func:`rms_planner.ocp.solve.solve_nlp`:

* its reported gradient is that of ``f + c'x`` while the line search measures f, from the
  optimum of f (x = u = 0): every step the solver computes raises f, a line search that
  finds nothing ends the solve as ``Line_Search_Failed`` (the solver has no restoration
  phase);
* a curvature of -1e50: no ``delta_w I`` the inertia correction may add makes the step's
  QP convex, the solve stops with a ``SolverError``.

The same NLP with a consistent gradient and a positive curvature is solved to its
optimum (least squares, written here), so the failures are the constructed ones.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from _stage_nlp import stage_nlp
from rms_planner.errors import SolverError
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solve import solve_nlp

N = 4
NX, NZ = 1, 2
N_VAR = (N - 1) * NZ + NX


def _tiny_nlp(*, start: float, curvature: float = 1.0, gradient_offset: float = 0.0) -> Nlp:
    """The NLP of the module docstring; variables ``[x0, u0, x1, u1, x2, u2, x3]``."""
    x = ca.MX.sym("x", N_VAR)
    states = [x[NZ * k] for k in range(N)]
    controls = [x[NZ * k + 1] for k in range(N - 1)]
    f = curvature * ca.sumsqr(x)
    g = ca.vertcat(states[0], *[states[k + 1] - states[k] - controls[k] for k in range(N - 1)])
    rows = np.array([start] + [0.0] * (N - 1))
    return stage_nlp(
        x,
        f,
        g,
        sizes=(N, NX, NZ),
        bounds=(np.full(N_VAR, -np.inf), np.full(N_VAR, np.inf), rows, rows.copy()),
        equality=[True] * int(g.numel()),
        start_row=0,
        label="tiny",
        gradient_offset=gradient_offset,
    )


def _solve(nlp: Nlp, x0: np.ndarray):
    return solve_nlp(nlp, "riccati", x0, max_iterations=50, tolerance=1e-9)


def test_the_tiny_nlp_solves_to_its_least_squares_optimum() -> None:
    """Controls u minimise |x_1..3|^2 + |u|^2 with x_k = 1 + u_0 + ... + u_k-1."""
    lower = np.tril(np.ones((N - 1, N - 1)))  # x_1..3 = 1 + lower @ u
    u = np.linalg.lstsq(
        np.vstack([lower, np.eye(N - 1)]), np.r_[-np.ones(N - 1), np.zeros(N - 1)], rcond=None
    )[0]
    states = np.r_[1.0, 1.0 + lower @ u]
    expected = np.zeros(N_VAR)
    expected[::NZ] = states
    expected[1::NZ] = u
    outcome = _solve(_tiny_nlp(start=1.0), np.r_[1.0, np.zeros(N_VAR - 1)])
    assert outcome.success, outcome.status
    assert outcome.status == "Solve_Succeeded"
    np.testing.assert_allclose(outcome.x, expected, atol=1e-7)


def test_a_line_search_that_finds_nothing_ends_as_line_search_failed() -> None:
    nlp = _tiny_nlp(start=0.0, gradient_offset=1.0)
    seen: list = []
    x0 = np.zeros(N_VAR)  # f's optimum, feasible: every step raises f
    outcome = solve_nlp(nlp, "riccati", x0, max_iterations=50, tolerance=1e-9, progress=seen.append)
    assert outcome.status.startswith("Line_Search_Failed: dual infeasibility ")
    assert not outcome.success
    assert outcome.iterations == 0  # the first search already failed
    assert len(seen) == 1
    np.testing.assert_array_equal(outcome.x, x0)  # the last accepted iterate
    assert outcome.objective == 0.0


def test_a_hessian_no_regularisation_can_fix_is_a_solver_error() -> None:
    nlp = _tiny_nlp(start=1.0, curvature=-1e50)
    with pytest.raises(SolverError, match="Hessian could not be regularised"):
        _solve(nlp, np.r_[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
