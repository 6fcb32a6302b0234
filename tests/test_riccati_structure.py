"""The riccati stage structure's index maps, on tiny stage-ordered NLPs built here.

The NLP: a state and a control per stage (``z_k = [x_k, u_k]``, the last stage only
``x_N-1``), gap rows ``x_k+1 - x_k - u_k^2 = 0`` (written in reverse stage order, so the
rows are not stage-ordered), the start row ``x_0 = 0`` and local inequalities
``u_k^2 + x_k u_k <= 1``. The objective and extra rows vary per test. Every map is checked
against CasADi's own dense derivatives; the Hessian's per-block maps (the fast path, taken
when all stages but the last share one pattern) against the general maps.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from _stage_nlp import stage_nlp
from rms_planner.errors import SolverError
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati.structure import StageStructure

N = 6
NX, NZ = 1, 2
N_VAR = (N - 1) * NZ + NX
X = ca.MX.sym("x", N_VAR)
STATES = [X[NZ * k] for k in range(N)]
CONTROLS = [X[NZ * k + 1] for k in range(N - 1)]
P = np.zeros(1)


def _nlp(f: ca.MX, extra_rows: list[ca.MX] | None = None, *, skip_gap: int | None = None) -> Nlp:
    """The NLP of the module docstring with objective ``f``; ``extra_rows`` are equalities."""
    gaps = [
        STATES[k + 1] - STATES[k] - CONTROLS[k] ** 2
        for k in reversed(range(N - 1))
        if k != skip_gap
    ]
    local_in = [CONTROLS[k] ** 2 + STATES[k] * CONTROLS[k] for k in range(N - 1)]
    extra = extra_rows or []
    g = ca.vertcat(*gaps, STATES[0], *local_in, *extra)
    equality = [True] * (len(gaps) + 1) + [False] * len(local_in) + [True] * len(extra)
    bounds = (
        np.full(N_VAR, -np.inf),
        np.full(N_VAR, np.inf),
        np.where(equality, 0.0, -np.inf),
        np.where(equality, 0.0, 1.0),
    )
    return stage_nlp(
        X,
        f,
        g,
        sizes=(N, NX, NZ),
        bounds=bounds,
        equality=equality,
        start_row=len(gaps),
        label="small",
    )


def _dense_hessian(nlp: Nlp, x: np.ndarray, lam: np.ndarray, scale: float) -> np.ndarray:
    upper = np.asarray(ca.DM(nlp.hess_lag(x, P, scale, lam)).full())
    return upper + np.triu(upper, 1).T


def _check_blocks(nlp: Nlp, st: StageStructure) -> None:
    """evaluate() and hessian() reproduce the dense Jacobian and Hessian entry by entry."""
    rng = np.random.default_rng(1)
    x, lam = rng.standard_normal(N_VAR), rng.standard_normal(nlp.n_constraints)
    b = st.evaluate(x, P)
    jac = np.asarray(ca.DM(nlp.jac_g(x, P)[1]).full())
    assert np.array_equal(b.jac.toarray(), jac)
    for k in range(N - 1):
        for i in range(NX):
            row = jac[st.gap_rows[k, i]]
            assert row[NZ * (k + 1) + i] == 1.0
            assert np.array_equal(-b.AB[k, i], row[NZ * k : NZ * (k + 1)])
    for rows, stages, blocks in (
        (st.eq_rows, st.eq_stage, b.g_eq),
        (st.in_rows, st.in_stage, b.j_in),
    ):
        for r, s, block in zip(rows, stages, blocks, strict=True):
            width = min(NZ, N_VAR - NZ * s)
            assert np.array_equal(block[:width], jac[r, NZ * s : NZ * s + width])
    h = st.hessian(x, P, lam, 2.0)
    dense = _dense_hessian(nlp, x, lam, 2.0)
    for k in range(N):
        width = min(NZ, N_VAR - NZ * k)
        assert np.array_equal(
            h[k, :width, :width], dense[NZ * k : NZ * k + width, NZ * k : NZ * k + width]
        )
    assert not h[N - 1, NX:].any() and not h[N - 1, :, NX:].any()


def test_rows_are_classified_and_the_blocks_reproduce_the_derivatives() -> None:
    nlp = _nlp(ca.sumsqr(X) + sum(s * u for s, u in zip(STATES, CONTROLS, strict=False)))
    st = StageStructure(nlp, NX, NZ)
    assert np.array_equal(st.gap_rows[:, 0], np.arange(N - 2, -1, -1))  # reversed order
    assert np.array_equal(st.eq_rows, [N - 1]) and np.array_equal(st.eq_stage, [0])
    assert np.array_equal(st.in_rows, np.arange(N, 2 * N - 1))
    assert np.array_equal(st.in_stage, np.arange(N - 1))
    assert st._h_block is not None  # the per-block Hessian maps
    _check_blocks(nlp, st)


def test_the_per_block_hessian_maps_equal_the_general_ones() -> None:
    nlp = _nlp(ca.sumsqr(X) + sum(s * u for s, u in zip(STATES, CONTROLS, strict=False)))
    st = StageStructure(nlp, NX, NZ)
    rng = np.random.default_rng(2)
    x, lam = rng.standard_normal(N_VAR), rng.standard_normal(nlp.n_constraints)
    fast = st.hessian(x, P, lam, 3.0).copy()
    st._h_block = None
    st._read_hessian(nlp)
    assert np.array_equal(st.hessian(x, P, lam, 3.0), fast)


def test_a_stage_with_its_own_hessian_pattern_gets_the_general_maps() -> None:
    # no x_2^2: stage 2's block has no (x, x) entry, the other stages' have
    f = ca.sumsqr(ca.vertcat(*[s for k, s in enumerate(STATES) if k != 2], *CONTROLS))
    nlp = _nlp(f)
    st = StageStructure(nlp, NX, NZ)
    assert st._h_block is None
    _check_blocks(nlp, st)


def test_a_hessian_that_couples_stages_is_refused() -> None:
    with pytest.raises(SolverError, match="couples stages"):
        StageStructure(_nlp(ca.sumsqr(X) + CONTROLS[1] * CONTROLS[2]), NX, NZ)


def test_a_row_over_three_stages_is_refused() -> None:
    with pytest.raises(SolverError, match=r"spans stages 1\.\.3"):
        StageStructure(_nlp(ca.sumsqr(X), [CONTROLS[1] + STATES[3]]), NX, NZ)


def test_a_state_without_a_gap_row_is_refused() -> None:
    with pytest.raises(SolverError, match="not every state"):
        StageStructure(_nlp(ca.sumsqr(X), skip_gap=2), NX, NZ)


def test_two_gap_rows_for_one_state_are_refused() -> None:
    second = STATES[3] - 2.0 * CONTROLS[2]  # a second row that defines x_3
    with pytest.raises(SolverError, match="not every state"):
        StageStructure(_nlp(ca.sumsqr(X), [second]), NX, NZ)
