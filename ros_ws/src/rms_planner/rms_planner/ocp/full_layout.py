"""The variables and the linear rows of the full discretisation (:mod:`rms_planner.ocp.full`).

Everything of the NLP that is numbers rather than symbols:

* :func:`stage_indices`: where each part of every stage lives in the variable vector
  ``x = [x_0, u_0, x_1, u_1, ..., x_N-1 (, spline coefficients)]`` (layout:
  :class:`rms_planner.ocp.stage.StageLayout`);
* :func:`variable_bounds`: the joint limits as box bounds, tightened so that the motion
  stays within them between samples (:class:`rms_planner.ocp.problem.JointLimits`);
* :func:`constraint_rows`: the rows stage by stage (the dynamics gap k, then the path
  constraints of stage k: start, rate bound, end at rest, spline ties), computed with
  numpy index arithmetic over all stages at once; their linear part as the entries of
  the first, a middle and the last stage (all middle stages are alike), which
  :func:`linear_part` assembles into the matrix without a Python object per entry; the
  nonlinear parts are placed by :mod:`rms_planner.ocp.full`;
* :class:`Packing`: a trajectory ``(q, qd, qdd)`` into ``x`` (an initial guess, with the
  vestibular states it drives) and back;
* the discrete vestibular model (:class:`FilterDynamics`) and its zero input
  :data:`REST_HEAD_INPUT`.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.problem import TUNED_WEIGHT_MIN, JointLimits, Trajectory
from rms_planner.ocp.stage import N_JOINTS, StageLayout, StageLibrary
from rms_planner.perception import REST_SPECIFIC_FORCE_M_S2

_ALPHA_BETA_MAX = 1.0

REST_HEAD_INPUT = np.array([*REST_SPECIFIC_FORCE_M_S2, 0.0, 0.0, 0.0])
"""``y_rest``: the perceived motion of sitting upright at rest, the vestibular model's zero."""


@dataclass(frozen=True)
class FilterDynamics:
    """The discrete vestibular model as the OCP uses it.

    Attributes:
        a: (n, n) state transition over one period.
        b: (n, 6) input matrix.
        steady: (n, 6) ``(I - a)^-1 b``: the state that a held input keeps.
    """

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    steady: NDArray[np.float64]

    @classmethod
    def from_model(cls, a: NDArray[np.float64], b: NDArray[np.float64]) -> FilterDynamics:
        """Take (A, B) of a discretised model and derive the steady-state map."""
        a = np.asarray(a, dtype=np.float64)
        b = np.asarray(b, dtype=np.float64)
        steady = np.asarray(np.linalg.solve(np.eye(a.shape[0]) - a, b), dtype=np.float64)
        return cls(a=a, b=b, steady=steady)


@dataclass(frozen=True)
class StageIndices:
    """Where the parts of every stage are in the variable vector x.

    Attributes:
        n: stages (samples).
        dt: the sample period, s.
        jerk: the acceleration is a state and the control the jerk.
        n_params: alpha, beta states per stage (2 when tuned).
        nv: vestibular states per stage.
        nx: states per stage.
        nz: variables per stage.
        n_stage_var: the stage variables (the last stage has no control).
        n_coef: spline coefficients per joint (0 without a control basis).
        n_var: all variables.
        q, qd, p, v: (n, .) indices of the positions, velocities, alpha and beta, the
            vestibular states.
        u: (n - 1, 7) indices of the controls.
        acc: indices of the accelerations (the states ``a``, (n, 7), with bounded
            jerk, else the controls).
        qqd: (n, 14) ``[q, qd]``; ``qqda``: (n - 1, 21) ``[q, qd, acc]``.
    """

    n: int
    dt: float
    jerk: bool
    n_params: int
    nv: int
    nx: int
    nz: int
    n_stage_var: int
    n_coef: int
    n_var: int
    q: NDArray[np.int_]
    qd: NDArray[np.int_]
    p: NDArray[np.int_]
    v: NDArray[np.int_]
    u: NDArray[np.int_]
    acc: NDArray[np.int_]
    qqd: NDArray[np.int_]
    qqda: NDArray[np.int_]


def stage_indices(
    n: int,
    dt: float,
    layout: StageLayout,
    control_basis: NDArray[np.float64] | None,
    filter_dynamics: FilterDynamics | None,
) -> StageIndices:
    """The variables: stage by stage ``x_0, u_0, ..., x_N-1``, then the coefficients.

    Args:
        n: stages (samples).
        dt: the sample period, s.
        layout: the stage layout.
        control_basis: the B-spline basis (coefficients after the stages), or None.
        filter_dynamics: the vestibular model (iff the layout has filter states).

    Raises:
        ValueError: filter dynamics missing or not matching the layout.
    """
    nj = N_JOINTS
    np_, nv, nx, nz = layout.n_params, layout.n_filter, layout.nx, layout.nz
    if (filter_dynamics is None) != (nv == 0) or (
        filter_dynamics is not None and filter_dynamics.a.shape != (nv, nv)
    ):
        msg = f"filter dynamics do not match the stage layout ({nv} filter states)"
        raise ValueError(msg)
    n_stage_var = (n - 1) * nz + nx
    n_coef = 0 if control_basis is None else int(control_basis.shape[1])
    jerk = layout.jerk
    offsets = np.arange(n) * nz
    q_idx = offsets[:, None] + np.arange(nj)
    qd_idx = offsets[:, None] + layout.qd.start + np.arange(nj)
    u_idx = offsets[: n - 1, None] + layout.u.start + np.arange(nj)
    acc_idx = offsets[:, None] + layout.a.start + np.arange(nj) if jerk else u_idx
    return StageIndices(
        n=n,
        dt=dt,
        jerk=jerk,
        n_params=np_,
        nv=nv,
        nx=nx,
        nz=nz,
        n_stage_var=n_stage_var,
        n_coef=n_coef,
        n_var=n_stage_var + nj * n_coef,
        q=q_idx,
        qd=qd_idx,
        p=offsets[:, None] + layout.p.start + np.arange(np_),
        v=offsets[:, None] + layout.v.start + np.arange(nv),
        u=u_idx,
        acc=acc_idx,
        qqd=np.hstack([q_idx, qd_idx]),
        qqda=np.hstack([q_idx[: n - 1], qd_idx[: n - 1], acc_idx[: n - 1]]),
    )


def variable_bounds(
    limits: JointLimits, ix: StageIndices
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(lbx, ubx): the joint limits, tightened between samples, alpha and beta in [0.01, 1]."""
    dt, jerk, n = ix.dt, ix.jerk, ix.n
    margin = limits.position_margin(dt)
    v_max = limits.qd_max - (limits.velocity_margin(dt) if jerk else 0.0)
    a_max = limits.qdd_max if jerk else np.zeros(0)
    x_lo = np.concatenate(
        [
            limits.q_min + margin,
            -v_max,
            -a_max,
            np.full(ix.n_params, TUNED_WEIGHT_MIN),
            np.full(ix.nv, -np.inf),
        ]
    )
    x_hi = np.concatenate(
        [
            limits.q_max - margin,
            v_max,
            a_max,
            np.full(ix.n_params, _ALPHA_BETA_MAX),
            np.full(ix.nv, np.inf),
        ]
    )
    u_max = limits.qddd_max if jerk else limits.qdd_max
    z_lo = np.concatenate([x_lo, -u_max])
    z_hi = np.concatenate([x_hi, u_max])
    c_bound = np.full(N_JOINTS * ix.n_coef, np.inf)
    lbx = np.concatenate([np.tile(z_lo, n - 1), x_lo, -c_bound])
    ubx = np.concatenate([np.tile(z_hi, n - 1), x_hi, c_bound])
    return lbx, ubx


@dataclass(frozen=True)
class StageBlock:
    """The linear entries of one stage's rows, in the stage's own coordinates.

    Attributes:
        rows, cols, vals: triplets; a row counts from the stage's first row, a column from
            its first variable (``[z_k, x_k+1]``: the gap's entries in the next stage's
            states follow at ``nz + i``).
        rhs: the constants of the stage's rows.
    """

    rows: NDArray[np.int_]
    cols: NDArray[np.int_]
    vals: NDArray[np.float64]
    rhs: NDArray[np.float64]


@dataclass(frozen=True)
class ConstraintRows:
    """The constraint rows of the NLP and the rows of each nonlinear kind.

    Attributes:
        count: the rows.
        stage_blocks: the linear entries and constants of stage 0, of any middle stage
            (1 .. N - 2, all alike) and of the last stage (the ones that exist).
        coefficients: the spline ties' entries in the coefficients (rows, cols, vals: global
            triplets; empty without a control basis).
        rhs: the constant of each row (``A x - rhs``).
        lbg, ubg: the bounds (equalities 0, inequalities set per reference).
        equality: per row, True for an equality.
        rate: (N - 1, n_rate) per stage k >= 1, its rate-bound rows.
        dynamics: (N - 1, nv) per stage k < N - 1, its vestibular-model gap rows (empty
            without the vestibular model).
        init: the rows of the vestibular model's initial state.
        start: the rows ``q_0 = q_start`` (fixed start pose).
        start_motion: the rows ``qd_0 = qd_start`` (and ``a_0 = qdd_start`` with bounded
            jerk); 0 (at rest) unless a receding-horizon window starts in motion
            (bounds set by :func:`rms_planner.ocp.full.with_data`).
    """

    count: int
    stage_blocks: list[StageBlock]
    coefficients: tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.float64]]
    rhs: NDArray[np.float64]
    lbg: NDArray[np.float64]
    ubg: NDArray[np.float64]
    equality: NDArray[np.bool_]
    rate: NDArray[np.int_]
    dynamics: NDArray[np.int_]
    init: NDArray[np.int_]
    start: NDArray[np.int_]
    start_motion: NDArray[np.int_]


_Term = tuple[
    NDArray[np.int_], NDArray[np.int_], int, NDArray[np.int_], NDArray[np.float64] | float
]
"""One entry per row of a kind: (local rows, index array, stage shift, its columns, values).

The entry of local row ``r[t]`` in stage k is ``idx[k + shift, c[t]]`` with value ``v[t]``.
"""


class _RowKinds:
    """The rows of every stage, kind by kind (gap, start, rate, end, spline), as arrays.

    Stage k holds, in this order, its dynamics gap (k < N - 1), the start rows (k = 0), the
    rate-bound rows (k > 0), the end rows (k = N - 1) and the spline ties; ``first[k, i]``
    is the first row of kind i in stage k.
    """

    GAP, START, RATE, END, SPLINE = range(5)

    def __init__(self, counts: NDArray[np.int_]) -> None:
        flat = counts.reshape(-1)
        self.first = (np.cumsum(flat) - flat).reshape(counts.shape)
        self.count = int(flat.sum())
        self.rhs = np.zeros(self.count)
        self.lbg = np.zeros(self.count)
        self.ubg = np.zeros(self.count)
        self.equality = np.ones(self.count, dtype=bool)
        self.triplets: list[tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.float64]]] = []
        n = counts.shape[0]
        self.stages = np.unique(np.array([0, 1, n - 1]).clip(0, n - 1))
        """The stages whose linear entries are built: the first, a middle one, the last."""

    def rows(
        self, kind: int, stages: NDArray[np.int_], local: NDArray[np.int_]
    ) -> NDArray[np.int_]:
        """(len(stages), len(local)) the rows ``local`` of a kind in the stages."""
        return self.first[stages, kind][:, None] + local[None, :]

    def linear(self, kind: int, stages: NDArray[np.int_], terms: list[_Term]) -> None:
        """The linear entries of rows of a kind in the stages (of :attr:`stages`)."""
        stages = np.intersect1d(stages, self.stages)
        for local, idx, shift, cols, vals in terms:
            rows = self.rows(kind, stages, local)
            c = idx[stages + shift][:, cols]
            v = np.broadcast_to(np.asarray(vals, dtype=np.float64), rows.shape)
            self.triplets.append((rows.reshape(-1), c.reshape(-1), v.reshape(-1)))

    def blocks(self, nz: int) -> list[StageBlock]:
        """The triplets so far, stage by stage (:attr:`stages`) in stage coordinates."""
        rows = np.concatenate([t[0] for t in self.triplets])
        cols = np.concatenate([t[1] for t in self.triplets])
        vals = np.concatenate([t[2] for t in self.triplets])
        first = self.first[:, 0]
        stage = np.searchsorted(first, rows, side="right") - 1
        out = []
        for k in self.stages:
            sel = stage == k
            end = self.count if k + 1 == first.size else first[k + 1]
            rhs = self.rhs[first[k] : end]
            out.append(StageBlock(rows[sel] - first[k], cols[sel] - k * nz, vals[sel], rhs))
        return out


def _unit(local: int, idx: NDArray[np.int_]) -> _Term:
    """Rows ``local, local + 1, ...`` of a stage: ``x[idx[k, j]] (+ nonlinear part) = 0``."""
    j = np.arange(idx.shape[1])
    return (local + j, idx, 0, j, 1.0)


def _gap_terms(
    ix: StageIndices, fd: FilterDynamics | None
) -> tuple[list[_Term], NDArray[np.float64]]:
    """The dynamics from stage k to k + 1 (module docstring): entries and constants of a gap."""
    dt, jerk = ix.dt, ix.jerk
    h2, h3 = dt * dt / 2.0, dt**3 / 6.0
    j7 = np.arange(N_JOINTS)
    terms: list[_Term] = [  # q_k+1 - q_k - dt qd_k - dt^2/2 a_k (- dt^3/6 jerk_k) = 0
        (j7, ix.q, 1, j7, 1.0),
        (j7, ix.q, 0, j7, -1.0),
        (j7, ix.qd, 0, j7, -dt),
        (j7, ix.acc, 0, j7, -h2),
    ]
    terms += [(j7, ix.u, 0, j7, -h3)] if jerk else []
    r = j7 + N_JOINTS  # qd_k+1 - qd_k - dt a_k (- dt^2/2 jerk_k) = 0
    terms += [(r, ix.qd, 1, j7, 1.0), (r, ix.qd, 0, j7, -1.0), (r, ix.acc, 0, j7, -dt)]
    terms += [(r, ix.u, 0, j7, -h2)] if jerk else []
    r0 = 2 * N_JOINTS
    if jerk:  # a_k+1 - a_k - dt jerk_k = 0
        r = j7 + r0
        terms += [(r, ix.acc, 1, j7, 1.0), (r, ix.acc, 0, j7, -1.0), (r, ix.u, 0, j7, -dt)]
        r0 += N_JOINTS
    jp = np.arange(ix.n_params)  # p_k+1 - p_k = 0
    terms += [(r0 + jp, ix.p, 1, jp, 1.0), (r0 + jp, ix.p, 0, jp, -1.0)]
    r0 += ix.n_params
    rhs = np.zeros(r0 + ix.nv)
    if fd is not None:  # v_k+1 - A v_k - B y_k = -B y_rest (B y_k placed by ocp.full)
        iv = np.arange(ix.nv)
        i_a, c_a = np.nonzero(fd.a)
        terms += [(r0 + iv, ix.v, 1, iv, 1.0), (r0 + i_a, ix.v, 0, c_a, -fd.a[i_a, c_a])]
        rhs[r0:] = [-float(fd.b[i] @ REST_HEAD_INPUT) for i in range(ix.nv)]
    return terms, rhs


def _spline_triplets(
    kinds: _RowKinds, ix: StageIndices, stages: NDArray[np.int_], control_basis: NDArray[np.float64]
) -> tuple[NDArray[np.int_], NDArray[np.int_], NDArray[np.float64]]:
    """The accelerations of the stages tied to the spline coefficients: qdd_k = B[k] C.

    The entries in the accelerations go with the stage blocks; returned: the entries in
    the coefficients (global triplets).
    """
    j7 = np.arange(N_JOINTS)
    kinds.linear(_RowKinds.SPLINE, stages, [(j7, ix.acc, 0, j7, 1.0)])
    k_nz, i_nz = np.nonzero(control_basis[stages])
    first = kinds.first[stages[k_nz], _RowKinds.SPLINE]
    vals = -control_basis[stages[k_nz], i_nz]
    parts = [  # qdd_k[j] - B[k] C[:, j] = 0
        (first + j, ix.n_stage_var + j * ix.n_coef + i_nz, vals) for j in range(N_JOINTS)
    ]
    return (
        np.concatenate([p[0] for p in parts]),
        np.concatenate([p[1] for p in parts]),
        np.concatenate([p[2] for p in parts]),
    )


def constraint_rows(
    ix: StageIndices,
    n_rate: int,
    fd: FilterDynamics | None,
    control_basis: NDArray[np.float64] | None,
    *,
    optimise_start: bool,
) -> ConstraintRows:
    """The rows stage by stage: gap k, then the path constraints of stage k.

    Stage 0 adds the fixed start pose (``q_0 = q_start``, bounds set by
    :func:`rms_planner.ocp.full.with_data`), the start at rest (``qd_0 = 0`` and
    ``a_0 = 0`` with bounded jerk) and the vestibular model's initial state
    (``v_0 - S [f_rest(q_0), 0] = -S y_rest``, the nonlinear part placed by
    :mod:`rms_planner.ocp.full`); stages k >= 1 the rate bound on T_lower (unbounded on
    T_higher, :func:`rms_planner.ocp.full.with_data`); the last stage the end at rest
    (qd = 0, and a = 0: without jerk the last u does not exist).
    """
    n, nj, jerk, nv = ix.n, N_JOINTS, ix.jerk, ix.nv
    terms, gap_rhs = _gap_terms(ix, fd)
    n_start = (0 if optimise_start else nj) + nj + (nj if jerk else 0) + nv
    counts = np.zeros((n, 5), dtype=int)
    counts[: n - 1, _RowKinds.GAP] = gap_rhs.size
    counts[0, _RowKinds.START] = n_start
    counts[1:, _RowKinds.RATE] = n_rate
    counts[n - 1, _RowKinds.END] = 2 * nj if jerk else nj
    spline_stages = np.arange(n if jerk else n - 1)
    if control_basis is not None:
        counts[spline_stages, _RowKinds.SPLINE] = nj
    kinds = _RowKinds(counts)
    gap_stages, zero, last = np.arange(n - 1), np.zeros(1, dtype=int), np.array([n - 1])
    kinds.linear(_RowKinds.GAP, gap_stages, terms)
    gap = kinds.rows(_RowKinds.GAP, gap_stages, np.arange(gap_rhs.size))
    kinds.rhs[gap] = gap_rhs
    s0 = 0 if optimise_start else nj  # the start: q_0, then qd_0 (and a_0), then v_0
    v0 = n_start - nv
    start_terms = [] if optimise_start else [_unit(0, ix.q)]
    start_terms += [_unit(s0, ix.qd)] + ([_unit(s0 + nj, ix.acc)] if jerk else [])
    start_terms += [_unit(v0, ix.v)] if nv else []
    kinds.linear(_RowKinds.START, zero, start_terms)
    start = kinds.rows(_RowKinds.START, zero, np.arange(n_start))[0]
    if fd is not None:
        kinds.rhs[start[v0:]] = [-float(fd.steady[i] @ REST_HEAD_INPUT) for i in range(nv)]
    rate = kinds.rows(_RowKinds.RATE, np.arange(1, n), np.arange(n_rate))
    kinds.lbg[rate] = -np.inf
    kinds.ubg[rate] = np.inf
    kinds.equality[rate] = False
    end_terms = [_unit(0, ix.qd)] + ([_unit(nj, ix.acc)] if jerk else [])
    kinds.linear(_RowKinds.END, last, end_terms)
    no_coefficients = (np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0))
    coefficients = (
        no_coefficients
        if control_basis is None
        else _spline_triplets(kinds, ix, spline_stages, control_basis)
    )
    return ConstraintRows(
        count=kinds.count,
        stage_blocks=kinds.blocks(ix.nz),
        coefficients=coefficients,
        rhs=kinds.rhs,
        lbg=kinds.lbg,
        ubg=kinds.ubg,
        equality=kinds.equality,
        rate=rate,
        dynamics=gap[:, gap_rhs.size - nv :],
        init=start[v0:],
        start=start[:s0],
        start_motion=start[s0:v0],
    )


def _sparse_column(v: NDArray[np.float64]) -> ca.DM:
    """A column vector holding only the nonzeros of ``v``."""
    nz = np.flatnonzero(v)
    return ca.DM.triplet(nz.tolist(), [0] * nz.size, v[nz].tolist(), v.size, 1)


def linear_part(cons: ConstraintRows, ix: StageIndices) -> tuple[ca.DM, ca.DM]:
    """``(A, b)``: the rows' linear part ``A x - b`` as CasADi matrices.

    Assembled from the stage blocks without a triplet per entry (a long reference has
    millions): ``D`` is the block diagonal of the stage blocks (the middle one repeated,
    a Kronecker product), each stage's columns ``[z_k, x_k+1]``, and ``M`` maps them to
    the variables (``z_k`` and the next stage's states overlap). Every entry of
    ``D M`` has exactly one term, so ``A`` holds the blocks' values exactly (and the
    sparsity and values of the triplets, entry for entry); the spline ties' entries in
    the coefficients are added as triplets. ``b`` holds only the nonzero constants
    (``A x - b`` is the same, bit for bit, as with a dense ``b``).
    """
    n, nz, nx = ix.n, ix.nz, ix.nx
    width = nz + nx
    blocks = cons.stage_blocks
    mats = [
        ca.DM.triplet(b.rows.tolist(), b.cols.tolist(), b.vals.tolist(), b.rhs.size, width)
        for b in blocks
    ]
    rhs = [_sparse_column(b.rhs) for b in blocks]
    if n >= 3:  # the middle stages, all alike
        mats[1] = ca.kron(ca.DM.eye(n - 2), mats[1])
        rhs[1] = ca.kron(ca.DM.ones(n - 2, 1), rhs[1])
    e_cur = ca.vertcat(ca.DM.eye(nz), ca.DM(nx, nz))
    e_next = ca.vertcat(ca.DM(nz, nz), ca.horzcat(ca.DM.eye(nx), ca.DM(nx, nz - nx)))
    to_next = ca.DM.triplet(list(range(n - 1)), list(range(1, n)), [1.0] * (n - 1), n, n)
    m = ca.kron(ca.DM.eye(n), e_cur) + ca.kron(to_next, e_next)
    m.resize(n * width, ix.n_stage_var)  # the last stage has no control
    a = ca.mtimes(ca.diagcat(*mats), m)
    rows, cols, vals = cons.coefficients
    if ix.n_coef:
        a = ca.horzcat(a, ca.DM(cons.count, ix.n_var - ix.n_stage_var))
        a = a + ca.DM.triplet(rows.tolist(), cols.tolist(), vals.tolist(), cons.count, ix.n_var)
    return a, ca.vertcat(*rhs)


class Packing:
    """Between the variable vector and the trajectory (Nlp's pack, unpack, coefficients)."""

    def __init__(
        self,
        ix: StageIndices,
        library: StageLibrary,
        fd: FilterDynamics | None,
        control_basis: NDArray[np.float64] | None,
    ) -> None:
        self.ix, self.layout, self.fd, self.control_basis = ix, library.layout, fd, control_basis
        self.head_numeric = None if fd is None or library.head is None else library.head.map(ix.n)
        self.rest_numeric = library.rest

    def unpack(self, xv: NDArray[np.float64]) -> tuple[Trajectory, float, float]:
        """The trajectory ``(q, qd, qdd)``, alpha and beta of a variable vector."""
        ix = self.ix
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        qdd = np.zeros((ix.n, N_JOINTS))
        qdd[: ix.acc.shape[0]] = xv[ix.acc]
        p_idx = ix.p
        a_v, b_v = (float(xv[p_idx[0, 0]]), float(xv[p_idx[0, 1]])) if ix.n_params else (0.0, 0.0)
        return (xv[ix.q], xv[ix.qd], qdd), a_v, b_v

    def coefficients(self, xv: NDArray[np.float64]) -> NDArray[np.float64]:
        """The (n_c, 7) spline coefficients of a variable vector."""
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        return xv[self.ix.n_stage_var :].reshape(N_JOINTS, self.ix.n_coef).T

    def pack(self, traj: Trajectory, a_v: float, b_v: float) -> NDArray[np.float64]:
        """The variable vector of a trajectory, alpha and beta (an initial guess)."""
        ix, fd = self.ix, self.fd
        q_t, qd_t, qdd_t = traj
        xv = np.zeros(ix.n_var)
        xv[ix.q] = q_t
        xv[ix.qd] = qd_t
        xv[ix.acc] = qdd_t[: ix.acc.shape[0]]
        if ix.jerk:
            xv[ix.u] = np.diff(qdd_t, axis=0) / ix.dt
        if ix.n_params:
            xv[ix.p[:, 0]] = a_v
            xv[ix.p[:, 1]] = b_v
        if fd is not None:
            xv[ix.v] = self._filter_states(fd, q_t, qd_t, qdd_t)
        if ix.n_coef:
            assert self.control_basis is not None
            m = ix.acc.shape[0]
            fit = np.linalg.lstsq(self.control_basis[:m], qdd_t[:m], rcond=None)[0]
            xv[ix.n_stage_var :] = fit.T.reshape(-1)
        return xv

    def _filter_states(
        self,
        fd: FilterDynamics,
        q_t: NDArray[np.float64],
        qd_t: NDArray[np.float64],
        qdd_t: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """The vestibular states that the guessed motion drives."""
        ix, layout = self.ix, self.layout
        assert self.head_numeric is not None and self.rest_numeric is not None
        n = ix.n
        z_num = np.zeros((ix.nz, n))
        z_num[layout.q] = q_t.T
        z_num[layout.qd] = qd_t.T
        z_num[layout.acc] = qdd_t.T
        if not ix.jerk:
            z_num[layout.u, -1] = 0.0
        y = np.asarray(self.head_numeric(z_num)).T - REST_HEAD_INPUT
        y_start = np.concatenate(
            [np.asarray(self.rest_numeric(z_num[:, 0])).reshape(-1), [0.0] * 3]
        )
        v = np.empty((n, ix.nv))
        v[0] = fd.steady @ (y_start - REST_HEAD_INPUT)
        for k in range(n - 1):
            v[k + 1] = fd.a @ v[k] + fd.b @ y[k]
        return v


__all__ = [
    "REST_HEAD_INPUT",
    "ConstraintRows",
    "FilterDynamics",
    "Packing",
    "StageBlock",
    "StageIndices",
    "constraint_rows",
    "linear_part",
    "stage_indices",
    "variable_bounds",
]
