"""The vectorised set-up of the full NLP against slow references, bit for bit.

:func:`rms_planner.ocp.full_layout.constraint_rows` and
:func:`~rms_planner.ocp.full_layout.linear_part` build the linear rows with numpy index
arithmetic and Kronecker products; ``_slow_rows`` below is the row-by-row construction
they replaced (one Python call per row and entry). The two must give the same matrix
(sparsity and values), constants, bounds and row sets for every layout. The objective's
gradient and the Hessian of :func:`rms_planner.ocp.full.build_full` are checked against
the stage functions evaluated stage by stage and placed by hand.
"""

from __future__ import annotations

import dataclasses
import itertools

import casadi as ca
import numpy as np
import pytest
from _optimiser_helpers import lateral_pulse_reference, real_robot
from numpy.typing import NDArray
from rms_planner.ocp.bspline import basis_matrix
from rms_planner.ocp.full_layout import (
    REST_HEAD_INPUT,
    FilterDynamics,
    StageIndices,
    constraint_rows,
    linear_part,
    stage_indices,
)
from rms_planner.ocp.stage import N_JOINTS, StageLayout
from rms_planner.offline.options import PlannerOptions
from rms_planner.offline.planner import build_problem

DT = 0.012


@dataclasses.dataclass
class _Slow:
    """The rows as the per-row construction appended them."""

    rows: list[int] = dataclasses.field(default_factory=list)
    cols: list[int] = dataclasses.field(default_factory=list)
    vals: list[float] = dataclasses.field(default_factory=list)
    rhs: list[float] = dataclasses.field(default_factory=list)
    lbg: list[float] = dataclasses.field(default_factory=list)
    ubg: list[float] = dataclasses.field(default_factory=list)
    equality: list[bool] = dataclasses.field(default_factory=list)
    rate: list[list[int]] = dataclasses.field(default_factory=list)
    dynamics: list[list[int]] = dataclasses.field(default_factory=list)
    init: list[int] = dataclasses.field(default_factory=list)
    start: list[int] = dataclasses.field(default_factory=list)
    start_motion: list[int] = dataclasses.field(default_factory=list)

    def linear(self, entries: list[tuple[int, float]], value: float = 0.0) -> int:
        row = len(self.rhs)
        for c, v in entries:
            self.rows.append(row)
            self.cols.append(int(c))
            self.vals.append(float(v))
        self.rhs.append(value)
        self.lbg.append(0.0)
        self.ubg.append(0.0)
        self.equality.append(True)
        return row

    def inequality(self) -> int:
        row = len(self.rhs)
        self.rhs.append(0.0)
        self.lbg.append(-np.inf)
        self.ubg.append(np.inf)
        self.equality.append(False)
        return row


def _slow_gap(s: _Slow, ix: StageIndices, k: int, fd: FilterDynamics | None) -> None:
    dt, jerk, h2, h3 = ix.dt, ix.jerk, ix.dt * ix.dt / 2.0, ix.dt**3 / 6.0
    for j in range(N_JOINTS):
        entries = [(ix.q[k + 1, j], 1.0), (ix.q[k, j], -1.0), (ix.qd[k, j], -dt)]
        entries += [(ix.acc[k, j], -h2)] + ([(ix.u[k, j], -h3)] if jerk else [])
        s.linear(entries)
    for j in range(N_JOINTS):
        entries = [(ix.qd[k + 1, j], 1.0), (ix.qd[k, j], -1.0), (ix.acc[k, j], -dt)]
        s.linear(entries + ([(ix.u[k, j], -h2)] if jerk else []))
    for j in range(N_JOINTS if jerk else 0):
        s.linear([(ix.acc[k + 1, j], 1.0), (ix.acc[k, j], -1.0), (ix.u[k, j], -dt)])
    for j in range(ix.n_params):
        s.linear([(ix.p[k + 1, j], 1.0), (ix.p[k, j], -1.0)])
    if fd is not None:
        stage_rows = []
        for i in range(ix.nv):
            entries = [(ix.v[k + 1, i], 1.0)]
            entries += [(ix.v[k, c], -fd.a[i, c]) for c in np.flatnonzero(fd.a[i])]
            stage_rows.append(s.linear(entries, -float(fd.b[i] @ REST_HEAD_INPUT)))
        s.dynamics.append(stage_rows)


def _slow_rows(
    ix: StageIndices,
    n_rate: int,
    fd: FilterDynamics | None,
    basis: NDArray[np.float64] | None,
    *,
    optimise_start: bool,
) -> _Slow:
    """The rows stage by stage, one call per row (the construction before vectorising)."""
    s = _Slow()
    n = ix.n
    for k in range(n):
        if k < n - 1:
            _slow_gap(s, ix, k, fd)
        if k == 0:
            if not optimise_start:
                s.start += [s.linear([(ix.q[0, j], 1.0)]) for j in range(N_JOINTS)]
            s.start_motion += [s.linear([(ix.qd[0, j], 1.0)]) for j in range(N_JOINTS)]
            for j in range(N_JOINTS if ix.jerk else 0):
                s.start_motion.append(s.linear([(ix.acc[0, j], 1.0)]))
            for i in range(ix.nv if fd is not None else 0):
                rhs = -float(fd.steady[i] @ REST_HEAD_INPUT)
                s.init.append(s.linear([(ix.v[0, i], 1.0)], rhs))
        if k > 0:
            s.rate.append([s.inequality() for _ in range(n_rate)])
        if k == n - 1:
            for j in range(N_JOINTS):
                s.linear([(ix.qd[k, j], 1.0)])
            for j in range(N_JOINTS if ix.jerk else 0):
                s.linear([(ix.acc[k, j], 1.0)])
        if basis is not None and (ix.jerk or k < n - 1):
            nzb = np.flatnonzero(basis[k])
            for j in range(N_JOINTS):
                c0 = ix.n_stage_var + j * ix.n_coef
                s.linear([(ix.acc[k, j], 1.0)] + [(c0 + i, -float(basis[k, i])) for i in nzb])
    return s


def _filter(nv: int) -> FilterDynamics:
    """A stable discrete model with some zeros in A (as the vestibular model has)."""
    rng = np.random.default_rng(nv)
    a = np.where(rng.random((nv, nv)) < 0.5, 0.0, 0.1 * rng.standard_normal((nv, nv)))
    a[np.diag_indices(nv)] = 0.9
    return FilterDynamics.from_model(a, rng.standard_normal((nv, 6)))


def _csc(m: ca.DM) -> tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.float64]]:
    sp = m.sparsity()
    return np.array(sp.colind()), np.array(sp.row()), np.array(m.nonzeros())


_LAYOUTS = [
    # (jerk, tuned, n_filter, n_rate, optimise_start, knots)
    (True, False, 0, 1, False, None),
    (False, False, 0, 1, False, None),
    (True, True, 0, 3, True, None),
    (False, True, 4, 3, False, None),
    (True, False, 4, 1, True, None),
    (True, False, 0, 1, False, 3),
    (False, True, 4, 3, True, 2),
]


@pytest.mark.parametrize(("layout_case", "n"), list(itertools.product(_LAYOUTS, [2, 3, 4, 41])))
def test_rows_match_the_per_row_construction(layout_case: tuple, n: int) -> None:
    jerk, tuned, nv, n_rate, free, knots = layout_case
    layout = StageLayout(tuned=tuned, n_filter=nv, n_rate=n_rate, jerk=jerk)
    fd = _filter(nv) if nv else None
    basis = None if knots is None else basis_matrix(knots, n, DT)
    ix = stage_indices(n, DT, layout, basis, fd)
    cons = constraint_rows(ix, n_rate, fd, basis, optimise_start=free)
    a, b = linear_part(cons, ix)
    slow = _slow_rows(ix, n_rate, fd, basis, optimise_start=free)
    ng = len(slow.rhs)
    a_ref = ca.DM.triplet(slow.rows, slow.cols, slow.vals, ng, ix.n_var)
    assert cons.count == ng
    assert a.shape == a_ref.shape
    for got, want in zip(_csc(a), _csc(a_ref), strict=True):
        assert got.dtype == want.dtype
        assert np.array_equal(got, want)
    assert np.array_equal(np.array(ca.densify(b)).reshape(-1), np.array(slow.rhs))
    assert np.array_equal(cons.rhs, np.array(slow.rhs))
    assert np.array_equal(cons.lbg, np.array(slow.lbg))
    assert np.array_equal(cons.ubg, np.array(slow.ubg))
    assert cons.equality.tolist() == slow.equality
    assert np.array_equal(cons.rate, np.array(slow.rate, dtype=int).reshape(-1, n_rate))
    assert np.array_equal(cons.dynamics.reshape(-1), np.array(slow.dynamics, dtype=int).reshape(-1))
    assert cons.init.tolist() == slow.init
    assert cons.start.tolist() == slow.start
    assert cons.start_motion.tolist() == slow.start_motion


_OPTIONS = {
    "thesis": PlannerOptions(alpha=0.3, beta=0.3, gamma=0.8),
    "held_acceleration": PlannerOptions(alpha=0.3, beta=0.3, gamma=0.8, jerk_limit=False),
    "tuned_free_axis_rate": PlannerOptions(
        tune_alpha_beta=True, optimise_start=True, rate_bound="perception"
    ),
}


@pytest.fixture(scope="module")
def robot():
    return real_robot()


@pytest.mark.parametrize("name", list(_OPTIONS))
def test_derivatives_match_the_stage_functions(name: str, robot) -> None:
    problem = build_problem(lateral_pulse_reference(1.1), _OPTIONS[name], robot=robot)
    nlp, library = problem.nlp, problem.library
    layout = library.layout
    n, nz, nx = nlp.n_samples, layout.nz, layout.nx
    rng = np.random.default_rng(3)
    x = 0.1 * rng.standard_normal(nlp.lbx.size)
    lam = rng.standard_normal(nlp.lbg.size)
    lam_f = 0.7
    z_all = np.concatenate([x, np.zeros(nz - nx)]).reshape(n, nz).T
    r_all = nlp.p_value.reshape(n, -1).T
    lam_w = np.zeros((nlp.rate_rows.shape[1], n))
    lam_w[:, nlp.rate_stages] = lam[nlp.rate_rows].T

    # the gradient: stage by stage, the last stage without its control
    grad_ref = np.concatenate(
        [np.array(library.cost_grad(z_all[:, k], r_all[:, k])).reshape(-1) for k in range(n)]
    )[: x.size]
    f, grad = nlp.grad_f(x, nlp.p_value)
    assert np.array_equal(np.array(grad).reshape(-1), grad_ref)
    f_ref = sum(float(library.cost(z_all[:, k], r_all[:, k])) for k in range(n))
    assert float(f) == pytest.approx(f_ref, rel=1e-12)

    # the Hessian: the stage blocks on the diagonal, the last one's states part
    blocks = [library.hess(z_all[:, k], r_all[:, k], lam_f, lam_w[:, k]) for k in range(n)]
    blocks[-1] = blocks[-1][:nx, :nx]
    hess_ref = ca.diagcat(*blocks)
    hess = nlp.hess_lag(x, nlp.p_value, lam_f, lam)
    assert hess.sparsity() == hess_ref.sparsity()
    assert np.array_equal(np.array(hess.nonzeros()), np.array(hess_ref.nonzeros()))
    assert hess.sparsity().is_triu()

    # the linear rows of the constraints and their Jacobian
    ix = stage_indices(n, DT, layout, None, None)
    slow = _slow_rows(ix, layout.n_rate, None, None, optimise_start=problem.options.optimise_start)
    a_ref = ca.DM.triplet(slow.rows, slow.cols, slow.vals, len(slow.rhs), x.size)
    g, jac = nlp.jac_g(x, nlp.p_value)
    linear_rows = np.setdiff1d(np.arange(len(slow.rhs)), nlp.rate_rows.reshape(-1))
    g_ref = np.array(ca.mtimes(a_ref, x)).reshape(-1)
    assert np.array_equal(np.array(g).reshape(-1)[linear_rows], g_ref[linear_rows])
    jac_lin, a_lin = jac[linear_rows.tolist(), :], a_ref[linear_rows.tolist(), :]
    for got, want in zip(_csc(jac_lin), _csc(a_lin), strict=True):
        assert np.array_equal(got, want)
    assert [bool(e) for e in nlp.equality] == slow.equality
