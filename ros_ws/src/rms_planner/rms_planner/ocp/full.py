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
:func:`rms_planner.evaluation.evaluate_motion` starts the simulator's model.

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
:func:`rms_planner.preprocess.rate_bounded`).

Cost: ``sum_k stage_cost(z_k, r_k)`` over all N samples (+ eq. 5.3 tuned).

The objective, its gradient, the constraints, their Jacobian and the exact Hessian of the
Lagrangian are assembled here from ``map`` calls of the compiled one-stage functions of
:mod:`rms_planner.ocp.stage` (block-diagonal Hessian: one block per stage), and handed to
the solver as ``grad_f`` / ``jac_g`` / ``hess_lag``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.cost import OMEGA_THRESHOLD_RAD_S
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.stage import N_HEAD, N_JOINTS, N_STAGE_DATA, StageLibrary
from rms_planner.options import TUNED_WEIGHT_MIN, Trajectory
from rms_planner.perception import REST_SPECIFIC_FORCE_M_S2
from rms_planner.preprocess import PreparedReference, rate_bounded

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
        return cls(a=a, b=b, steady=np.linalg.solve(np.eye(a.shape[0]) - a, b))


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
    """

    prep: PreparedReference
    alpha: float
    beta: float
    gamma: float
    q_start: NDArray[np.float64]
    perceived_reference: NDArray[np.float64] | None = None
    rate_bounds: NDArray[np.float64] | None = None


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


class _Rows:
    """The constraint rows as they are appended: linear triplets, bounds, kinds."""

    def __init__(self) -> None:
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.rhs: list[float] = []
        self.lbg: list[float] = []
        self.ubg: list[float] = []
        self.equality: list[bool] = []

    @property
    def count(self) -> int:
        return len(self.rhs)

    def linear(self, entries: list[tuple[int, float]], value: float = 0.0) -> int:
        """Append ``sum(v * x[c]) (+ nonlinear part) == value``; return its row."""
        row = self.count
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
        """Append a nonlinear inequality row (bounds set per reference); return its row."""
        row = self.count
        self.rhs.append(0.0)
        self.lbg.append(-np.inf)
        self.ubg.append(np.inf)
        self.equality.append(False)
        return row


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
    n = data.prep.n_samples
    dt = float(data.prep.dt_s)
    nj = N_JOINTS
    np_, nv, nx, nz = layout.n_params, layout.n_filter, layout.nx, layout.nz
    if (filter_dynamics is None) != (nv == 0) or (
        filter_dynamics is not None and filter_dynamics.a.shape != (nv, nv)
    ):
        msg = f"filter dynamics do not match the stage layout ({nv} filter states)"
        raise ValueError(msg)
    n_stage_var = (n - 1) * nz + nx
    n_coef = 0 if control_basis is None else int(control_basis.shape[1])
    n_var = n_stage_var + nj * n_coef
    jerk = layout.jerk
    margin = limits.position_margin(dt)
    v_max = limits.qd_max - (limits.velocity_margin(dt) if jerk else 0.0)
    p = ca.MX.sym("p", N_STAGE_DATA * n)
    r_data = ca.reshape(p, N_STAGE_DATA, n)

    # ---- bounds and layout -------------------------------------------------------
    a_max = limits.qdd_max if jerk else np.zeros(0)
    x_lo = np.concatenate(
        [
            limits.q_min + margin,
            -v_max,
            -a_max,
            np.full(np_, TUNED_WEIGHT_MIN),
            np.full(nv, -np.inf),
        ]
    )
    x_hi = np.concatenate(
        [
            limits.q_max - margin,
            v_max,
            a_max,
            np.full(np_, _ALPHA_BETA_MAX),
            np.full(nv, np.inf),
        ]
    )
    u_max = limits.qddd_max if jerk else limits.qdd_max
    z_lo = np.concatenate([x_lo, -u_max])
    z_hi = np.concatenate([x_hi, u_max])
    c_bound = np.full(nj * n_coef, np.inf)
    lbx = np.concatenate([np.tile(z_lo, n - 1), x_lo, -c_bound])
    ubx = np.concatenate([np.tile(z_hi, n - 1), x_hi, c_bound])
    offsets = np.arange(n) * nz
    q_idx = offsets[:, None] + np.arange(nj)
    qd_idx = offsets[:, None] + layout.qd.start + np.arange(nj)
    p_idx = offsets[:, None] + layout.p.start + np.arange(np_)
    v_idx = offsets[:, None] + layout.v.start + np.arange(nv)
    u_idx = offsets[: n - 1, None] + layout.u.start + np.arange(nj)
    acc_idx = offsets[:, None] + layout.a.start + np.arange(nj) if jerk else u_idx
    qqd_idx = np.hstack([q_idx, qd_idx])
    qqda_idx = np.hstack([q_idx[: n - 1], qd_idx[: n - 1], acc_idx[: n - 1]])

    # ---- constraints: linear part as triplets, nonlinear rows placed separately --
    rows = _Rows()
    rate_rows: list[list[int]] = []
    dyn_rows: list[list[int]] = []
    init_rows: list[int] = []
    start_rows: list[int] = []
    fd = filter_dynamics
    h2, h3 = dt * dt / 2.0, dt**3 / 6.0
    for k in range(n):
        if k < n - 1:
            for j in range(nj):  # q_k+1 - q_k - dt qd_k - dt^2/2 a_k (- dt^3/6 jerk_k) = 0
                entries = [(q_idx[k + 1, j], 1.0), (q_idx[k, j], -1.0), (qd_idx[k, j], -dt)]
                entries += [(acc_idx[k, j], -h2)] + ([(u_idx[k, j], -h3)] if jerk else [])
                rows.linear(entries)
            for j in range(nj):  # qd_k+1 - qd_k - dt a_k (- dt^2/2 jerk_k) = 0
                entries = [(qd_idx[k + 1, j], 1.0), (qd_idx[k, j], -1.0), (acc_idx[k, j], -dt)]
                rows.linear(entries + ([(u_idx[k, j], -h2)] if jerk else []))
            for j in range(nj if jerk else 0):  # a_k+1 - a_k - dt jerk_k = 0
                rows.linear([(acc_idx[k + 1, j], 1.0), (acc_idx[k, j], -1.0), (u_idx[k, j], -dt)])
            for j in range(np_):  # p_k+1 - p_k = 0
                rows.linear([(p_idx[k + 1, j], 1.0), (p_idx[k, j], -1.0)])
            if fd is not None:  # v_k+1 - A v_k - B y_k = -B y_rest (B y_k placed below)
                stage_rows = []
                for i in range(nv):
                    entries = [(v_idx[k + 1, i], 1.0)]
                    entries += [(v_idx[k, c], -fd.a[i, c]) for c in np.flatnonzero(fd.a[i])]
                    stage_rows.append(rows.linear(entries, -float(fd.b[i] @ REST_HEAD_INPUT)))
                dyn_rows.append(stage_rows)
        if k == 0:
            if not optimise_start:
                for j in range(nj):  # q_0 = q_start (bounds set by with_data)
                    start_rows.append(rows.linear([(q_idx[0, j], 1.0)]))
            for j in range(nj):  # at rest: qd_0 = 0 (and a_0 = 0 with bounded jerk)
                rows.linear([(qd_idx[0, j], 1.0)])
            for j in range(nj if jerk else 0):
                rows.linear([(acc_idx[0, j], 1.0)])
            if fd is not None:  # v_0 - S [f_rest(q_0), 0] = -S y_rest (S f_rest placed below)
                for i in range(nv):
                    init_rows.append(
                        rows.linear([(v_idx[0, i], 1.0)], -float(fd.steady[i] @ REST_HEAD_INPUT))
                    )
        if k > 0:  # the rate bound on T_lower; unbounded on T_higher (with_data)
            rate_rows.append([rows.inequality() for _ in range(layout.n_rate)])
        if k == n - 1:  # at rest: qd = 0 (and a = 0; without jerk the last u does not exist)
            for j in range(nj):
                rows.linear([(qd_idx[k, j], 1.0)])
            for j in range(nj if jerk else 0):
                rows.linear([(acc_idx[k, j], 1.0)])
        if control_basis is not None and (jerk or k < n - 1):
            nzb = np.flatnonzero(control_basis[k])
            for j in range(nj):  # qdd_k[j] - B[k] C[:, j] = 0
                c0 = n_stage_var + j * n_coef
                rows.linear(
                    [(acc_idx[k, j], 1.0)] + [(c0 + i, -float(control_basis[k, i])) for i in nzb]
                )
    ng = rows.count
    shape = (ng, n_var)
    a_lin = ca.DM.triplet(rows.rows, rows.cols, rows.vals, ng, n_var)
    b_lin = ca.DM(rows.rhs)
    rate_rows_arr = np.asarray(rate_rows, dtype=int).reshape(-1, layout.n_rate)

    # ---- symbolic assembly from mapped stage functions ---------------------------
    x = ca.MX.sym("x", n_var)
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    z_main = ca.reshape(x[: (n - 1) * nz], nz, n - 1)
    z_last = ca.vertcat(x[(n - 1) * nz : n_stage_var], ca.MX.zeros(nj, 1))
    z_all = ca.horzcat(z_main, z_last)
    f = ca.sum2(library.cost.map(n)(z_all, r_data))
    grad_all = library.cost_grad.map(n)(z_all, r_data)
    grad = ca.vertcat(
        ca.vec(grad_all[:, : n - 1]), grad_all[:nx, n - 1], ca.MX.zeros(nj * n_coef, 1)
    )

    g = ca.mtimes(a_lin, x) - b_lin
    jac = ca.MX(a_lin)
    hess_extra: list[ca.MX] = []
    if n > 1:
        z_rate = z_all[:, 1:]
        c_rate = library.rate.map(n - 1)(z_rate)
        g = g + _placed(c_rate, rate_rows_arr, np.zeros((n - 1, 1), dtype=int), (ng, 1))
        jac = jac + _placed(library.rate_jac.map(n - 1)(z_rate), rate_rows_arr, qqd_idx[1:], shape)
        lam_rate = ca.reshape(lam_g[rate_rows_arr.reshape(-1).tolist()], layout.n_rate, n - 1)
        lam_w = ca.horzcat(ca.MX.zeros(layout.n_rate, 1), lam_rate)
    else:
        lam_w = ca.MX.zeros(layout.n_rate, 1)
    if fd is not None:
        assert library.head is not None and library.head_jac is not None
        assert library.rest is not None and library.rest_jac is not None
        dyn = np.asarray(dyn_rows, dtype=int).reshape(-1, nv)
        init = np.asarray(init_rows, dtype=int)[None, :]
        b_mx, s_f = ca.DM(fd.b), ca.DM(fd.steady[:, :3])
        y_all = library.head.map(n)(z_all)
        jy_all = library.head_jac.map(n)(z_all)
        one = np.zeros((1, 1), dtype=int)
        z_0 = z_all[:, 0]
        g = g + _placed(-ca.mtimes(s_f, library.rest(z_0)), init, one, (ng, 1))
        jac = jac + _placed(-ca.mtimes(s_f, library.rest_jac(z_0)), init, q_idx[:1], shape)
        mu_rest = ca.horzcat(
            -ca.mtimes(s_f.T, lam_g[init.reshape(-1).tolist()]), ca.MX.zeros(3, n - 1)
        )
        mu_all = ca.MX.zeros(N_HEAD, n)
        if n > 1:
            rows_col = np.zeros((n - 1, 1), dtype=int)
            g = g + _placed(-ca.mtimes(b_mx, y_all[:, : n - 1]), dyn, rows_col, (ng, 1))
            jb = -ca.mtimes(b_mx, jy_all[:, : 3 * nj * (n - 1)])
            jac = jac + _placed(jb, dyn, qqda_idx, shape)
            lam_dyn = ca.reshape(lam_g[dyn.reshape(-1).tolist()], nv, n - 1)
            mu_all = ca.horzcat(-ca.mtimes(b_mx.T, lam_dyn), ca.MX.zeros(N_HEAD, 1))
        hess_extra += [mu_all, mu_rest]
    hess_all = library.hess.map(n)(z_all, r_data, lam_f, lam_w, *hess_extra)
    block = library.hess.sparsity_out(0)
    sp_main = ca.diagcat(*([block] * (n - 1)))
    h_main = ca.sparsity_cast(hess_all[:, : (n - 1) * nz], sp_main)
    h_last = hess_all[:nx, (n - 1) * nz : (n - 1) * nz + nx]
    hess = ca.diagcat(h_main, h_last, ca.MX(nj * n_coef, nj * n_coef))

    grad_f = ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad"])
    jac_g = ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    hess_lag = ca.Function(
        "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["hess"]
    )
    head_numeric = None if fd is None else library.head.map(n)
    rest_numeric = library.rest

    def unpack(xv: NDArray[np.float64]) -> tuple[Trajectory, float, float]:
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        qdd = np.zeros((n, nj))
        qdd[: acc_idx.shape[0]] = xv[acc_idx]
        a_v, b_v = (float(xv[p_idx[0, 0]]), float(xv[p_idx[0, 1]])) if np_ else (0.0, 0.0)
        return (xv[q_idx], xv[qd_idx], qdd), a_v, b_v

    def coefficients(xv: NDArray[np.float64]) -> NDArray[np.float64]:
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        return xv[n_stage_var:].reshape(nj, n_coef).T

    def pack(traj: Trajectory, a_v: float, b_v: float) -> NDArray[np.float64]:
        q_t, qd_t, qdd_t = traj
        xv = np.zeros(n_var)
        xv[q_idx] = q_t
        xv[qd_idx] = qd_t
        xv[acc_idx] = qdd_t[: acc_idx.shape[0]]
        if jerk:
            xv[u_idx] = np.diff(qdd_t, axis=0) / dt
        if np_:
            xv[p_idx[:, 0]] = a_v
            xv[p_idx[:, 1]] = b_v
        if fd is not None:  # the vestibular states that the guessed motion drives
            z_num = np.zeros((nz, n))
            z_num[layout.q] = q_t.T
            z_num[layout.qd] = qd_t.T
            z_num[layout.acc] = qdd_t.T
            if not jerk:
                z_num[layout.u, -1] = 0.0
            y = np.asarray(head_numeric(z_num)).T - REST_HEAD_INPUT
            y_start = np.concatenate([np.asarray(rest_numeric(z_num[:, 0])).reshape(-1), [0.0] * 3])
            v = np.empty((n, nv))
            v[0] = fd.steady @ (y_start - REST_HEAD_INPUT)
            for k in range(n - 1):
                v[k + 1] = fd.a @ v[k] + fd.b @ y[k]
            xv[v_idx] = v
        if n_coef:
            m = acc_idx.shape[0]
            fit = np.linalg.lstsq(control_basis[:m], qdd_t[:m], rcond=None)[0]
            xv[n_stage_var:] = fit.T.reshape(-1)
        return xv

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
        lbg=np.asarray(rows.lbg, dtype=np.float64),
        ubg=np.asarray(rows.ubg, dtype=np.float64),
        equality=rows.equality,
        unpack=unpack,
        pack=pack,
        label=label,
        stage_structure=control_basis is None,
        n_free=n_var
        if control_basis is None
        else nj * n_coef + (0 if not optimise_start else nj) + np_,
        coefficients=coefficients,
        start_rows=np.asarray(start_rows, dtype=int),
        rate_rows=rate_rows_arr,
        rate_stages=np.arange(1, n, dtype=int),
        n_samples=n,
        stage_sizes=(nx, nz) if control_basis is None else None,
    )
    return with_data(nlp, data)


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
    bounds = np.asarray(data.rate_bounds if per_axis else [OMEGA_THRESHOLD_RAD_S])
    applies = rate_bounded(prep.angular_velocity_filtered, bounds)[nlp.rate_stages]
    if per_axis:  # -T_i <= omega_i <= T_i
        bound = np.where(applies, bounds[None, :], np.inf)
        lbg[nlp.rate_rows] = -bound
    else:  # |omega|^2 <= omega_thres^2
        bound = np.where(applies, bounds[None, :] ** 2, np.inf)
    ubg[nlp.rate_rows] = bound
    p_value = stage_data(data).T.reshape(-1)
    return dataclasses.replace(nlp, lbg=lbg, ubg=ubg, p_value=p_value)


__all__ = [
    "REST_HEAD_INPUT",
    "FilterDynamics",
    "ProblemData",
    "build_full",
    "stage_data",
    "with_data",
]
