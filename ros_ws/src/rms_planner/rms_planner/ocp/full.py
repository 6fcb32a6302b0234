"""Full discretisation: one joint acceleration per 12 ms sample, exact double integrator.

Stage k = 0 .. N-1 (one per reference sample) has the state ``x_k = [q_k, qd_k]`` (plus
``p_k = [alpha, beta]`` when they are tuned) and, except the last, the control
``u_k = qdd_k``, constant over [t_k, t_k+1] (zero-order hold, as the KUKA controller plays
it). The gap constraints are the exact discretisation of the double integrator:

    q_k+1  = q_k + dt qd_k + dt^2/2 u_k
    qd_k+1 = qd_k + dt u_k
    p_k+1  = p_k

The variables are ordered x_0, u_0, x_1, u_1, ..., x_N-1, and the constraints stage by
stage (gap k, then the path constraints of stage k, which depend on x_k, u_k only), the
structure FATROP detects (``structure_detection='auto'``); IPOPT solves the very same NLP.
Global decision variables (alpha, beta) are carried as states with ``p_k+1 = p_k``; a free
start pose is simply a free x_0.

Constraints: box bounds on q (tightened by :meth:`JointLimits.position_margin` so q stays
within limits between samples too), qd (linear in between, so sample bounds suffice) and
u; the start at rest ``qd_0 = 0`` and ``q_0 = q_start`` when fixed; the end at rest
``qd_N-1 = 0`` and ``qdd_N-1 = 0`` (the last sample carries no control); and
``|omega_P(q_k, qd_k)|^2 <= omega_thres^2`` on T_lower (k >= 1; at k = 0 the robot rests).

Cost: ``sum_k dt * stage_cost(q_k, qd_k, qdd_k)`` over all N samples (+ eq. 5.3 tuned).

The objective, its gradient, the constraints, their Jacobian and the exact Hessian of the
Lagrangian are assembled here from ``map`` calls of the compiled one-stage functions of
:mod:`rms_planner.ocp.stage` (block-diagonal Hessian: one dense block per stage), and
handed to the solver as ``grad_f`` / ``jac_g`` / ``hess_lag``.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.cost import OMEGA_THRESHOLD_RAD_S
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.stage import N_JOINTS, StageLibrary
from rms_planner.options import TUNED_WEIGHT_MIN, Trajectory
from rms_planner.preprocess import PreparedReference

_ALPHA_BETA_MAX = 1.0


def stage_data(
    prep: PreparedReference, *, alpha: float, beta: float, gamma: float
) -> NDArray[np.float64]:
    """The (12, N) stage data matrix ``r`` (see :mod:`rms_planner.ocp.stage`)."""
    n = prep.n_samples
    r = np.zeros((12, n))
    r[0:3] = np.asarray(prep.specific_force_head).T
    r[3:6] = np.asarray(prep.angular_velocity_filtered).T
    r[6] = np.asarray(prep.higher, dtype=float)
    r[7, 0] = 1.0
    r[8] = gamma
    r[9] = prep.dt_s
    r[10] = alpha
    r[11] = beta
    return r


def build_full(
    prep: PreparedReference,
    limits: JointLimits,
    library: StageLibrary,
    *,
    alpha: float,
    beta: float,
    gamma: float,
    q_start: NDArray[np.float64],
    optimise_start: bool,
    control_basis: NDArray[np.float64] | None = None,
    label: str = "full",
) -> Nlp:
    """Build the full-resolution NLP (see the module docstring).

    Args:
        prep: the prepared reference (N samples).
        limits: joint limits.
        library: stage functions (``library.tuned``: alpha, beta are decision variables
            in [0.01, 1] with eq. 5.3).
        alpha: fixed alpha, or its initial guess when tuned.
        beta: fixed beta, or its initial guess when tuned.
        gamma: fixed gamma.
        q_start: (7,) start pose (fixed, or the initial guess when optimised).
        optimise_start: free start pose within the limits.
        control_basis: (N, n_c) basis matrix B; when given, the controls are tied to
            7 n_c spline coefficients by the linear constraints ``u_k = B[k] C``
            (coefficients appended after the stage variables, axis-major). The problem
            loses the stage structure (IPOPT only).
        label: the discretisation label.

    Returns:
        The NLP with its layout and derivative functions.
    """
    n = prep.n_samples
    dt = float(prep.dt_s)
    nj = N_JOINTS
    tuned = library.tuned
    np_ = 2 if tuned else 0
    nx = 2 * nj + np_
    nz = nx + nj
    n_stage_var = (n - 1) * nz + nx
    n_coef = 0 if control_basis is None else int(control_basis.shape[1])
    n_var = n_stage_var + nj * n_coef
    margin = limits.position_margin(dt)
    p = ca.MX.sym("p", 12 * n)
    r_data = ca.reshape(p, 12, n)

    # ---- bounds and layout -------------------------------------------------------
    x_lo = np.concatenate([limits.q_min + margin, -limits.qd_max, np.full(np_, TUNED_WEIGHT_MIN)])
    x_hi = np.concatenate([limits.q_max - margin, limits.qd_max, np.full(np_, _ALPHA_BETA_MAX)])
    z_lo = np.concatenate([x_lo, -limits.qdd_max])
    z_hi = np.concatenate([x_hi, limits.qdd_max])
    c_bound = np.full(nj * n_coef, np.inf)
    lbx = np.concatenate([np.tile(z_lo, n - 1), x_lo, -c_bound])
    ubx = np.concatenate([np.tile(z_hi, n - 1), x_hi, c_bound])
    offsets = np.arange(n) * nz
    q_idx = offsets[:, None] + np.arange(nj)
    qd_idx = offsets[:, None] + nj + np.arange(nj)
    p_idx = offsets[:, None] + 2 * nj + np.arange(np_)
    u_idx = offsets[: n - 1, None] + nx + np.arange(nj)

    # ---- constraints: linear part as triplets, nonlinear rate rows separately ------
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    rhs: list[float] = []
    lbg: list[float] = []
    ubg: list[float] = []
    equality: list[bool] = []
    rate_rows: list[int] = []
    rate_stages: list[int] = []
    start_rows: list[int] = []
    row = 0

    def lin_row(entries: list[tuple[int, float]], value: float) -> None:
        nonlocal row
        for c, v in entries:
            rows.append(row)
            cols.append(int(c))
            vals.append(v)
        rhs.append(value)
        lbg.append(0.0)
        ubg.append(0.0)
        equality.append(True)
        row += 1

    for k in range(n):
        if k < n - 1:
            o, on = offsets[k], offsets[k + 1]
            for j in range(nj):  # q_k+1 - q_k - dt qd_k - dt^2/2 u_k = 0
                lin_row(
                    [(on + j, 1.0), (o + j, -1.0), (o + nj + j, -dt), (o + nx + j, -0.5 * dt * dt)],
                    0.0,
                )
            for j in range(nj):  # qd_k+1 - qd_k - dt u_k = 0
                lin_row([(on + nj + j, 1.0), (o + nj + j, -1.0), (o + nx + j, -dt)], 0.0)
            for j in range(np_):  # p_k+1 - p_k = 0
                lin_row([(on + 2 * nj + j, 1.0), (o + 2 * nj + j, -1.0)], 0.0)
        if k == 0:
            if not optimise_start:
                for j in range(nj):  # q_0 = q_start (bounds set by problem_data)
                    start_rows.append(row)
                    lin_row([(q_idx[0, j], 1.0)], 0.0)
            for j in range(nj):
                lin_row([(qd_idx[0, j], 1.0)], 0.0)
        if k > 0:  # |omega|^2 <= thres^2 on T_lower; unbounded on T_higher (problem_data)
            rate_rows.append(row)
            rate_stages.append(k)
            rhs.append(0.0)
            lbg.append(-np.inf)
            ubg.append(np.inf)
            equality.append(False)
            row += 1
        if k == n - 1:
            for j in range(nj):
                lin_row([(qd_idx[k, j], 1.0)], 0.0)
        if control_basis is not None and k < n - 1:
            nzb = np.flatnonzero(control_basis[k])
            for j in range(nj):  # u_k[j] - B[k] C[:, j] = 0
                c0 = n_stage_var + j * n_coef
                lin_row(
                    [(u_idx[k, j], 1.0)] + [(c0 + i, -float(control_basis[k, i])) for i in nzb],
                    0.0,
                )
    ng = row
    a_lin = ca.DM.triplet(rows, cols, vals, ng, n_var)
    b_lin = ca.DM(rhs)
    n_rate = len(rate_rows)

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
    if n_rate:
        z_rate = z_all[:, rate_stages]
        w2 = library.rate2.map(n_rate)(z_rate)
        place = ca.DM.triplet(rate_rows, list(range(n_rate)), [1.0] * n_rate, ng, n_rate)
        g = g + ca.mtimes(place, w2.T)
        rate_cols: list[int] = []
        rate_row_of_nz: list[int] = []
        for r_i, k in zip(rate_rows, rate_stages, strict=True):
            for c in list(q_idx[k]) + list(qd_idx[k]):
                rate_cols.append(int(c))
                rate_row_of_nz.append(r_i)
        sp_rate = ca.Sparsity.triplet(ng, n_var, rate_row_of_nz, rate_cols)
        jac_rate = ca.sparsity_cast(ca.vec(library.rate2_grad.map(n_rate)(z_rate)), sp_rate)
        jac = ca.MX(a_lin) + jac_rate
        select = ca.DM.triplet(list(range(n_rate)), rate_stages, [1.0] * n_rate, n_rate, n)
        lam_w = ca.mtimes(lam_g[rate_rows].T, select)
    else:
        jac = ca.MX(a_lin)
        lam_w = ca.MX.zeros(1, n)
    hess_all = library.hess.map(n)(z_all, r_data, lam_f, lam_w)
    block = ca.Sparsity.upper(nz)
    sp_main = ca.diagcat(*([block] * (n - 1)))
    h_main = ca.sparsity_cast(hess_all[:, : (n - 1) * nz], sp_main)
    h_last = hess_all[:nx, (n - 1) * nz : (n - 1) * nz + nx]
    hess = ca.diagcat(h_main, h_last, ca.MX(nj * n_coef, nj * n_coef))

    grad_f = ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad"])
    jac_g = ca.Function("nlp_jac_g", [x, p], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    hess_lag = ca.Function(
        "nlp_hess_l", [x, p, lam_f, lam_g], [hess], ["x", "p", "lam_f", "lam_g"], ["hess"]
    )

    def unpack(xv: NDArray[np.float64]) -> tuple[Trajectory, float, float]:
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        qdd = np.zeros((n, nj))
        qdd[: n - 1] = xv[u_idx]
        a_v, b_v = (float(xv[p_idx[0, 0]]), float(xv[p_idx[0, 1]])) if np_ else (alpha, beta)
        return (xv[q_idx], xv[qd_idx], qdd), a_v, b_v

    def coefficients(xv: NDArray[np.float64]) -> NDArray[np.float64]:
        xv = np.asarray(xv, dtype=np.float64).reshape(-1)
        return xv[n_stage_var:].reshape(nj, n_coef).T

    def pack(traj: Trajectory, a_v: float, b_v: float) -> NDArray[np.float64]:
        q_t, qd_t, qdd_t = traj
        xv = np.zeros(n_var)
        xv[q_idx] = q_t
        xv[qd_idx] = qd_t
        xv[u_idx] = qdd_t[: n - 1]
        if np_:
            xv[p_idx[:, 0]] = a_v
            xv[p_idx[:, 1]] = b_v
        if n_coef:
            fit = np.linalg.lstsq(control_basis[: n - 1], qdd_t[: n - 1], rcond=None)[0]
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
        lbg=np.asarray(lbg, dtype=np.float64),
        ubg=np.asarray(ubg, dtype=np.float64),
        equality=equality,
        unpack=unpack,
        pack=pack,
        label=label,
        stage_structure=control_basis is None,
        n_free=n_var
        if control_basis is None
        else nj * n_coef + (0 if not optimise_start else nj) + np_,
        coefficients=coefficients,
        start_rows=np.asarray(start_rows, dtype=int),
        rate_rows=np.asarray(rate_rows, dtype=int),
        rate_stages=np.asarray(rate_stages, dtype=int),
        n_samples=n,
    )
    return with_data(nlp, prep, alpha=alpha, beta=beta, gamma=gamma, q_start=q_start)


def with_data(
    nlp: Nlp,
    prep: PreparedReference,
    *,
    alpha: float,
    beta: float,
    gamma: float,
    q_start: NDArray[np.float64],
) -> Nlp:
    """The same NLP structure with the data of another reference / start pose / weights.

    The structure (variables, constraint rows, derivative functions, and so the solver
    built from it) depends only on N, the discretisation, the flags and the limits; the
    reference, the weights, the T_lower pattern and a fixed start pose enter as the
    parameter vector and the constraint bounds set here. A cached structure can so be
    solved again without rebuilding anything.

    Args:
        nlp: an NLP from :func:`build_full`.
        prep: the prepared reference (same N).
        alpha: fixed alpha (or the tuned initial guess).
        beta: fixed beta.
        gamma: gamma.
        q_start: (7,) fixed start pose (ignored when the start is free).

    Returns:
        A copy of ``nlp`` with ``p_value``, ``lbg``, ``ubg`` for this data.

    Raises:
        ValueError: the reference length differs from the NLP's.
    """
    if prep.n_samples != nlp.n_samples:
        msg = f"reference has {prep.n_samples} samples, the NLP {nlp.n_samples}"
        raise ValueError(msg)
    lbg = nlp.lbg.copy()
    ubg = nlp.ubg.copy()
    if nlp.start_rows.size:
        lbg[nlp.start_rows] = q_start
        ubg[nlp.start_rows] = q_start
    lower = ~np.asarray(prep.higher)[nlp.rate_stages]
    ubg[nlp.rate_rows] = np.where(lower, OMEGA_THRESHOLD_RAD_S**2, np.inf)
    p_value = stage_data(prep, alpha=alpha, beta=beta, gamma=gamma).T.reshape(-1)
    return dataclasses.replace(nlp, lbg=lbg, ubg=ubg, p_value=p_value)


__all__ = ["build_full", "stage_data", "with_data"]
