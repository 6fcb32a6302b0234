"""Full discretisation: one control per 12 ms sample, exact integrator steps.

Stage k = 0 .. N-1 (one per reference sample) has the state ``x_k`` and, except the last,
the control ``u_k``, constant over [t_k, t_k+1] (layout:
:class:`rms_planner.ocp.stage.StageLayout`). Two dynamics:

* **bounded jerk** (default): ``x_k = [q_k, qd_k, a_k, p_k, v_k]``, the control is the jerk
  ``u_k``; the acceleration is linear between samples, exactly as a triple integrator::

      q_k+1  = q_k + dt qd_k + dt^2/2 a_k + dt^3/6 u_k
      qd_k+1 = qd_k + dt a_k + dt^2/2 u_k
      a_k+1  = a_k + dt u_k

* **held acceleration** (the thesis's double integrator, ``jerk_limit: false``):
  ``x_k = [q_k, qd_k, p_k, v_k]``, the control is the acceleration ``u_k`` held over the
  period (zero-order hold)::

      q_k+1  = q_k + dt qd_k + dt^2/2 u_k
      qd_k+1 = qd_k + dt u_k

and for both ``p_k+1 = p_k`` (alpha, beta, only when they are tuned) and the vestibular
model (only with the vestibular cost)::

      v_k+1  = A v_k + B (y(q_k, qd_k, qdd_k) - y_rest)

with ``y = [f, omega]`` the perceived motion of the stage and (A, B) the exact
zero-order-hold discretisation of :mod:`rms_planner.perception` (the model's input is the
12 ms sample held over the period, the same treatment as the reference it is compared
with). ``v_0`` is the model's steady state for resting in the start pose (the occupant
sits still before the ride), ``v_0 = (I - A)^-1 B ([f(q_0, 0, 0), 0] - y_rest)``, as
:func:`rms_planner.judge.evaluate.evaluate_motion` starts the simulator's model.

The variables are ordered x_0, u_0, x_1, u_1, ..., x_N-1, and the constraints stage by
stage (gap k, then the path constraints of stage k, which depend on x_k, u_k only), the
structure FATROP detects (``structure_detection='auto'``); IPOPT solves the very same NLP.
Global decision variables (alpha, beta) are carried as states with ``p_k+1 = p_k``; a free
start pose is simply a free x_0.

Constraints: box bounds on q (tightened by :meth:`JointLimits.position_margin` so q stays
within limits between samples too), qd (linear in between with a held acceleration, so
sample bounds suffice; quadratic with bounded jerk, tightened by
:meth:`JointLimits.velocity_margin`), the acceleration (at the samples; linear or constant
in between) and the jerk; the start at rest ``qd_0 = 0`` (and ``a_0 = 0``) and
``q_0 = q_start`` when fixed; the end at rest ``qd_N-1 = 0`` and ``qdd_N-1 = 0`` (with a
held acceleration the last sample carries no control); and the rate bound on T_lower
(k >= 1; at k = 0 the robot rests): the thesis's ``|omega_P(q_k, qd_k)|^2 <=
omega_thres^2`` on T_lower, or per head axis ``|omega_P,i| <= threshold_i`` wherever the
reference's own rate about that axis is below it (``rate_bound: perception``;
:func:`rms_planner.reference.preprocess.rate_bounded`).

Cost: ``sum_k stage_cost(z_k, r_k)`` over all N samples (+ eq. 5.3 tuned).

The objective, its gradient, the constraints, their Jacobian and the exact Hessian of the
Lagrangian are assembled here from ``map`` calls of the compiled one-stage functions of
:mod:`rms_planner.ocp.stage` (block-diagonal Hessian: one block per stage), and handed to
the solver as ``grad_f`` / ``jac_g`` / ``hess_lag``. The numbers among them (the
variables' indices and bounds, the linear rows, packing a trajectory into the variables)
are :mod:`rms_planner.ocp.full_layout`'s; :func:`build_full` puts them together.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.full_layout import (
    ConstraintRows,
    FilterDynamics,
    Packing,
    StageIndices,
    constraint_rows,
    linear_part,
    stage_indices,
    variable_bounds,
)
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.stage import N_HEAD, N_JOINTS, N_STAGE_DATA, StageLibrary
from rms_planner.reference.preprocess import PreparedReference, rate_bounded
from rms_planner.reference.thresholds import OMEGA_THRESHOLD_RAD_S


@dataclass(frozen=True)
class ProblemData:
    """What a solve needs besides the structure: the reference, weights, start pose.

    Attributes:
        prep: the prepared reference (N samples).
        alpha: fixed alpha (or the tuned initial guess).
        beta: fixed beta.
        gamma: gamma.
        q_start: (7,) fixed start pose (the initial guess when the start is free).
        perceived_reference: (N, 6) the reference through the vestibular model
            (vestibular cost), else None.
        rate_bounds: (3,) per-axis T_lower rate bounds, rad/s, or None for the thesis's
            bound on the norm.
        qd_start: (7,) the start's velocity (a receding-horizon window), None: at rest.
        qdd_start: (7,) the start's acceleration (bounded jerk), None: 0.
        filter_start: the vestibular model's initial state minus the steady state of
            resting in ``q_start`` (a window of a ride in motion), None: 0.
        rate_applies: (N, n_rate) where the rate bound applies, None: the rule of
            :func:`rms_planner.reference.preprocess.rate_bounded` on ``prep``.
    """

    prep: PreparedReference
    alpha: float
    beta: float
    gamma: float
    q_start: NDArray[np.float64]
    perceived_reference: NDArray[np.float64] | None = None
    rate_bounds: NDArray[np.float64] | None = None
    qd_start: NDArray[np.float64] | None = None
    qdd_start: NDArray[np.float64] | None = None
    filter_start: NDArray[np.float64] | None = None
    rate_applies: NDArray[np.bool_] | None = None


def stage_data(data: ProblemData) -> NDArray[np.float64]:
    """The (12, N) stage data matrix ``r`` (see :mod:`rms_planner.ocp.stage`)."""
    prep = data.prep
    n = prep.n_samples
    r = np.zeros((N_STAGE_DATA, n))
    if data.perceived_reference is None:
        r[0:3] = np.asarray(prep.specific_force_head).T
        r[3:6] = np.asarray(prep.angular_velocity_filtered).T
    else:
        r[0:6] = np.asarray(data.perceived_reference).T
    r[6] = np.asarray(prep.higher, dtype=float)
    r[7, 0] = 1.0
    r[8] = data.gamma
    r[9] = prep.dt_s
    r[10] = data.alpha
    r[11] = data.beta
    return r


def _placed(
    values: ca.MX, rows: NDArray[np.int_], cols: NDArray[np.int_], shape: tuple[int, int]
) -> ca.MX:
    """Scatter the nonzeros of ``values`` into a sparse (ng x n_var) matrix.

    ``rows`` (S, r) and ``cols`` (S, c) give, per stage s, the rows and columns of a dense
    (r x c) block; ``values`` holds the blocks side by side in stage order (r x S c).
    Rows and columns increase within and across stages, so the column-major order of the
    blocks is the order of the sparse matrix's nonzeros.
    """
    r_idx = np.repeat(rows[:, None, :], cols.shape[1], axis=1)
    c_idx = np.repeat(cols[:, :, None], rows.shape[1], axis=2)
    sp = ca.Sparsity.triplet(*shape, r_idx.reshape(-1).tolist(), c_idx.reshape(-1).tolist())
    return ca.sparsity_cast(ca.vec(values), sp)


@dataclass(frozen=True)
class _Symbols:
    """The NLP's symbols.

    Attributes:
        x: the variables.
        p: the stage data (12 N); ``r_data`` the same as a (12, N) matrix.
        lam_f: the objective's weight in the Lagrangian.
        lam_g: the constraints' multipliers.
        z_all: (nz, N) the stage variables of x (the last stage's control 0).
        shape: (ng, n_var), the constraint Jacobian's.
    """

    x: ca.MX
    p: ca.MX
    r_data: ca.MX
    lam_f: ca.MX
    lam_g: ca.MX
    z_all: ca.MX
    shape: tuple[int, int]


def _objective(library: StageLibrary, sym: _Symbols, ix: StageIndices) -> tuple[ca.MX, ca.MX]:
    """The objective, the sum of the stage costs, and its gradient."""
    n = ix.n
    f = ca.sum2(library.cost.map(n)(sym.z_all, sym.r_data))
    grad_all = library.cost_grad.map(n)(sym.z_all, sym.r_data)
    # the last stage has no control: the first n_stage_var entries (a prefix, no copy)
    grad = ca.vertcat(ca.vec(grad_all)[: ix.n_stage_var], ca.MX.zeros(N_JOINTS * ix.n_coef, 1))
    return f, grad


def _rate_bound(
    library: StageLibrary,
    sym: _Symbols,
    ix: StageIndices,
    rate_rows: NDArray[np.int_],
    constraints: tuple[ca.MX, ca.MX],
) -> tuple[ca.MX, ca.MX, ca.MX]:
    """The rate-bound rows (stages k >= 1) added to (g, jac); and their multipliers.

    Returns:
        g, its Jacobian, and ``lam_w`` (n_rate, N): the rate rows' multipliers per stage.
    """
    g, jac = constraints
    n, n_rate = ix.n, library.layout.n_rate
    ng = sym.shape[0]
    if n == 1:
        return g, jac, ca.MX.zeros(n_rate, 1)
    z_rate = sym.z_all[:, 1:]
    c_rate = library.rate.map(n - 1)(z_rate)
    g = g + _placed(c_rate, rate_rows, np.zeros((n - 1, 1), dtype=int), (ng, 1))
    jac = jac + _placed(library.rate_jac.map(n - 1)(z_rate), rate_rows, ix.qqd[1:], sym.shape)
    lam_rate = ca.reshape(sym.lam_g[rate_rows.reshape(-1).tolist()], n_rate, n - 1)
    return g, jac, ca.horzcat(ca.MX.zeros(n_rate, 1), lam_rate)


def _vestibular_model(
    library: StageLibrary,
    sym: _Symbols,
    ix: StageIndices,
    fd: FilterDynamics,
    cons: ConstraintRows,
    *,
    constraints: tuple[ca.MX, ca.MX],
) -> tuple[ca.MX, ca.MX, list[ca.MX]]:
    """The vestibular model's rows added to (g, jac): the head motion driving it, its start.

    Returns:
        g, its Jacobian, and the stage Hessian's further multipliers ``[mu, mu_rest]``.
    """
    assert library.head is not None and library.head_jac is not None
    assert library.rest is not None and library.rest_jac is not None
    g, jac = constraints
    n, nv, ng, shape = ix.n, ix.nv, sym.shape[0], sym.shape
    z_all, lam_g = sym.z_all, sym.lam_g
    dyn = np.asarray(cons.dynamics, dtype=int).reshape(-1, nv)
    init = np.asarray(cons.init, dtype=int)[None, :]
    b_mx, s_f = ca.DM(fd.b), ca.DM(fd.steady[:, :3])
    y_all = library.head.map(n)(z_all)
    jy_all = library.head_jac.map(n)(z_all)
    one = np.zeros((1, 1), dtype=int)
    z_0 = z_all[:, 0]
    g = g + _placed(-ca.mtimes(s_f, library.rest(z_0)), init, one, (ng, 1))
    jac = jac + _placed(-ca.mtimes(s_f, library.rest_jac(z_0)), init, ix.q[:1], shape)
    mu_rest = ca.horzcat(-ca.mtimes(s_f.T, lam_g[init.reshape(-1).tolist()]), ca.MX.zeros(3, n - 1))
    mu_all = ca.MX.zeros(N_HEAD, n)
    if n > 1:
        rows_col = np.zeros((n - 1, 1), dtype=int)
        g = g + _placed(-ca.mtimes(b_mx, y_all[:, : n - 1]), dyn, rows_col, (ng, 1))
        jb = -ca.mtimes(b_mx, jy_all[:, : 3 * N_JOINTS * (n - 1)])
        jac = jac + _placed(jb, dyn, ix.qqda, shape)
        lam_dyn = ca.reshape(lam_g[dyn.reshape(-1).tolist()], nv, n - 1)
        mu_all = ca.horzcat(-ca.mtimes(b_mx.T, lam_dyn), ca.MX.zeros(N_HEAD, 1))
    return g, jac, [mu_all, mu_rest]


def _hessian(
    library: StageLibrary,
    sym: _Symbols,
    ix: StageIndices,
    lam_w: ca.MX,
    hess_extra: list[ca.MX],
) -> ca.MX:
    """The Lagrangian's Hessian: one block per stage (upper triangles)."""
    n, nx = ix.n, ix.nx
    block = library.hess.sparsity_out(0)
    if not block.is_triu():  # the prefix cast below relies on it
        msg = "full: the stage Hessian must be an upper triangle"
        raise ValueError(msg)
    # The stage block's nonzeros as a dense column: the map's output is then dense, whose
    # sparsity CasADi makes far faster than the repeated block pattern (50 000 stages).
    args = library.hess.mx_in()
    nonzeros = ca.sparsity_cast(library.hess.call(args)[0], ca.Sparsity.dense(block.nnz(), 1))
    stage = ca.Function("hess_nonzeros", args, [nonzeros])
    hess_all = stage.map(n)(sym.z_all, sym.r_data, sym.lam_f, lam_w, *hess_extra)
    # The last stage has no control: its block's states part. The block being an upper
    # triangle, those are its first nonzeros, so the Hessian's nonzeros are a prefix of
    # hess_all's, cast (not copied piecewise) into the block diagonal.
    last = ca.DM(block, ca.DM(range(block.nnz())))[:nx, :nx].sparsity()
    n_c = N_JOINTS * ix.n_coef
    sp = ca.diagcat(*([block] * (n - 1)), last, ca.Sparsity(n_c, n_c))
    m = (n - 1) * block.nnz() + last.nnz()
    return ca.sparsity_cast(hess_all if m == hess_all.nnz() else hess_all.nz[:m], sp)


def build_full(
    data: ProblemData,
    limits: JointLimits,
    library: StageLibrary,
    *,
    optimise_start: bool,
    control_basis: NDArray[np.float64] | None = None,
    label: str = "full",
    filter_dynamics: FilterDynamics | None = None,
) -> Nlp:
    """Build the full-resolution NLP (see the module docstring).

    The steps: the variables and their bounds, the constraint rows (dynamics gaps,
    start, rate bound, end, spline ties), then the symbolic objective, constraints,
    Jacobian and Hessian from the mapped stage functions.

    Args:
        data: the reference, weights and start pose.
        limits: joint limits.
        library: stage functions (layout: tuned alpha, beta in [0.01, 1] with eq. 5.3;
            vestibular states; rate rows per stage).
        optimise_start: free start pose within the limits.
        control_basis: (N, n_c) basis matrix B; when given, the controls are tied to
            7 n_c spline coefficients by the linear constraints ``u_k = B[k] C``
            (coefficients appended after the stage variables, axis-major). The problem
            loses the stage structure (IPOPT only).
        label: the discretisation label.
        filter_dynamics: the discrete vestibular model (needed iff the layout has
            filter states).

    Returns:
        The NLP with its layout and derivative functions.

    Raises:
        ValueError: filter dynamics missing or not matching the layout.
    """
    layout = library.layout
    fd = filter_dynamics
    ix = stage_indices(data.prep.n_samples, float(data.prep.dt_s), layout, control_basis, fd)
    n, nz, n_var = ix.n, ix.nz, ix.n_var
    p = ca.MX.sym("p", N_STAGE_DATA * n)
    r_data = ca.reshape(p, N_STAGE_DATA, n)
    lbx, ubx = variable_bounds(limits, ix)
    cons = constraint_rows(ix, layout.n_rate, fd, control_basis, optimise_start=optimise_start)
    ng = cons.count
    a_lin, b_lin = linear_part(cons, ix)
    rate_rows = np.asarray(cons.rate, dtype=int).reshape(-1, layout.n_rate)

    x = ca.MX.sym("x", n_var)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    x_stages = x if ix.n_coef == 0 else x[: ix.n_stage_var]
    z_all = ca.reshape(ca.vertcat(x_stages, ca.MX.zeros(N_JOINTS, 1)), nz, n)  # last u: 0
    sym = _Symbols(x, p, r_data, lam_f, lam_g, z_all, (ng, n_var))
    f, grad = _objective(library, sym, ix)
    nonlinear = (ca.MX(ng, 1), ca.MX(ng, n_var))
    g_nl, jac_nl, lam_w = _rate_bound(library, sym, ix, rate_rows, nonlinear)
    hess_extra: list[ca.MX] = []
    if fd is not None:
        g_nl, jac_nl, hess_extra = _vestibular_model(
            library, sym, ix, fd, cons, constraints=(g_nl, jac_nl)
        )
    # The linear part in the Jacobian's sparsity (explicit zeros where the nonlinear parts
    # are; no entry has both kinds): one constant for A x and the Jacobian, which an
    # evaluation copies once, not projected into the union again. A x is unchanged (the
    # zeros add +0.0 to rows whose linear part is empty; x is finite).
    a_mx = ca.MX(ca.project(a_lin, a_lin.sparsity().unite(jac_nl.sparsity())))
    g = ca.mtimes(a_mx, x) - b_lin + g_nl
    jac = a_mx + jac_nl
    hess = _hessian(library, sym, ix, lam_w, hess_extra)

    grad_f = ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad"])
    jac_g = ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    hess_lag = ca.Function(
        "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["hess"]
    )
    packing = Packing(ix, library, fd, control_basis)
    nlp = Nlp(
        x=x,
        p=p,
        f=f,
        g=g,
        grad_f=grad_f,
        jac_g=jac_g,
        hess_lag=hess_lag,
        lbx=lbx,
        ubx=ubx,
        lbg=np.asarray(cons.lbg, dtype=np.float64),
        ubg=np.asarray(cons.ubg, dtype=np.float64),
        equality=cons.equality.tolist(),
        unpack=packing.unpack,
        pack=packing.pack,
        label=label,
        stage_structure=control_basis is None,
        n_free=n_var
        if control_basis is None
        else N_JOINTS * ix.n_coef + (0 if not optimise_start else N_JOINTS) + ix.n_params,
        coefficients=packing.coefficients,
        start_rows=np.asarray(cons.start, dtype=int),
        rate_rows=rate_rows,
        rate_stages=np.arange(1, n, dtype=int),
        n_samples=n,
        stage_sizes=(ix.nx, nz) if control_basis is None else None,
        start_motion_rows=np.asarray(cons.start_motion, dtype=int),
        filter_init_rows=np.asarray(cons.init, dtype=int),
    )
    return with_data(nlp, data)


def _set_start_motion(
    nlp: Nlp, data: ProblemData, lbg: NDArray[np.float64], ubg: NDArray[np.float64]
) -> None:
    """The start's velocity, acceleration and vestibular state into the start rows' bounds."""
    rows = nlp.start_motion_rows
    if rows is not None and rows.size:
        zero = np.zeros(N_JOINTS)
        qd0 = zero if data.qd_start is None else np.asarray(data.qd_start, dtype=np.float64)
        qdd0 = zero if data.qdd_start is None else np.asarray(data.qdd_start, dtype=np.float64)
        motion = np.concatenate([qd0, qdd0])[: rows.size]
        lbg[rows] = motion
        ubg[rows] = motion
    init = nlp.filter_init_rows
    if init is not None and init.size:
        offset = np.zeros(init.size) if data.filter_start is None else data.filter_start
        lbg[init] = offset
        ubg[init] = offset


def with_data(nlp: Nlp, data: ProblemData) -> Nlp:
    """The same NLP structure with the data of another reference / start pose / weights.

    The structure (variables, constraint rows, derivative functions, and so the solver
    built from it) depends only on N, the discretisation, the flags, the perception model
    and the limits; the reference, the weights, the T_lower pattern, the rate bounds and
    a fixed start pose enter as the parameter vector and the constraint bounds set here.
    A cached structure can so be solved again without rebuilding anything.

    Args:
        nlp: an NLP from :func:`build_full`.
        data: the reference (same N), weights, start pose and rate bounds.

    Returns:
        A copy of ``nlp`` with ``p_value``, ``lbg``, ``ubg`` for this data.

    Raises:
        ValueError: the reference length differs from the NLP's, or the rate bounds do
            not fit its rate rows.
    """
    prep = data.prep
    if prep.n_samples != nlp.n_samples:
        msg = f"reference has {prep.n_samples} samples, the NLP {nlp.n_samples}"
        raise ValueError(msg)
    per_axis = data.rate_bounds is not None
    if nlp.rate_rows.shape[1] != (3 if per_axis else 1):
        msg = f"rate bounds {data.rate_bounds} do not fit {nlp.rate_rows.shape[1]} rate rows"
        raise ValueError(msg)
    lbg = nlp.lbg.copy()
    ubg = nlp.ubg.copy()
    if nlp.start_rows.size:
        lbg[nlp.start_rows] = data.q_start
        ubg[nlp.start_rows] = data.q_start
    _set_start_motion(nlp, data, lbg, ubg)
    bounds = np.asarray(data.rate_bounds if per_axis else [OMEGA_THRESHOLD_RAD_S])
    applies = (
        rate_bounded(prep.angular_velocity_filtered, bounds)
        if data.rate_applies is None
        else np.asarray(data.rate_applies, dtype=bool)
    )[nlp.rate_stages]
    if per_axis:  # -T_i <= omega_i <= T_i
        bound = np.where(applies, bounds[None, :], np.inf)
        lbg[nlp.rate_rows] = -bound
    else:  # |omega|^2 <= omega_thres^2
        bound = np.where(applies, bounds[None, :] ** 2, np.inf)
    ubg[nlp.rate_rows] = bound
    p_value = stage_data(data).T.reshape(-1)
    return dataclasses.replace(nlp, lbg=lbg, ubg=ubg, p_value=p_value)


__all__ = [
    "ProblemData",
    "build_full",
    "stage_data",
    "with_data",
]
