"""A primal-dual interior point for the stage-structured NLP, O(N) per iteration.

The solver ``riccati``: the algorithm is IPOPT's (Wächter & Biegler 2006) with its
default parameters, so that it reaches the same optimum on the same NLP, but its Newton
step is solved by the stage QP of :mod:`rms_planner.ocp.stage_qp` (a Riccati recursion
in C between two small dense end blocks) instead of a sparse LDL' factorisation (MUMPS)
of the whole KKT matrix:

* the NLP is the one IPOPT solves (:class:`rms_planner.ocp.problem.Nlp`: the same
  objective, constraints, exact Lagrangian Hessian and bounds), read as stages by
  :class:`rms_planner.ocp.stage_structure.StageStructure`;
* inequality rows get slacks ``s`` (``g(x) - s = 0``, bounds on ``s``); with the
  bound multipliers they are condensed into the stage Hessians (``J' Sigma_s J``), so
  the step is an equality-constrained QP over the chain;
* barrier: monotone (Fiacco-McCormick) with ``mu_init`` 0.1, ``kappa_mu`` 0.2,
  ``theta_mu`` 1.5, ``kappa_eps`` 10; fraction to the boundary ``max(0.99, 1 - mu)``;
  bounds relaxed by 1e-8 relative and the start pushed inside (``bound_push``,
  ``bound_frac`` 1e-2, 1e-6 from a warm start);
* inertia correction: the step's QP must be convex on the constraints' null space
  (Riccati ``Q_uu`` positive definite, dense blocks of the right inertia), else
  ``delta_w I`` is added (1e-4 first, x100 / x8 up, /3 next time);
* filter line search (switching condition, Armijo on the barrier function,
  sufficient decrease of the constraint violation otherwise), backtracking by halves;
* termination: the scaled optimality error of IPOPT <= ``tol``, the constraint
  violation <= ``tol``, the complementarity <= 1e-4 and the dual infeasibility <= 1
  unscaled; multipliers initialised by least squares (dropped if above 1000).

Not implemented (IPOPT has them): the feasibility restoration phase (a line search that
fails ends the solve with status ``Line_Search_Failed``), second-order corrections and
the watchdog; IPOPT's gradient-based NLP scaling, which acts only on gradients above 100
(the planner's objective gradients are below 6 at the start, its constraint rows below
10), so it leaves this NLP unchanged. ``objective_scale`` is IPOPT's
``obj_scaling_factor``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp import riccati_c, stage_qp
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solve import ProgressInfo, SolveOutcome, infeasibility
from rms_planner.ocp.stage_structure import Blocks, StageStructure

_T = TypeVar("_T")

BOUND_RELAX = 1e-8
S_MAX = 100.0
KAPPA_EPS = 10.0
KAPPA_MU = 0.2
THETA_MU = 1.5
KAPPA_SIGMA = 1e10
TAU_MIN = 0.99
GAMMA_THETA = 1e-5
GAMMA_PHI = 1e-8
DELTA = 1.0
S_THETA = 1.1
S_PHI = 2.3
ETA_PHI = 1e-8
ALPHA_MIN_FRAC = 0.05
DELTA_W_INIT = 1e-4
DELTA_W_MAX = 1e40
DELTA_W_MIN = 1e-20
KAPPA_W_PLUS_BAR = 100.0
KAPPA_W_PLUS = 8.0
KAPPA_W_MINUS = 1.0 / 3.0
COMPL_INF_TOL = 1e-4
DUAL_INF_TOL = 1.0
MULT_INIT_MAX = 1e3
ALPHA_FLOOR = 1e-16


@dataclass(frozen=True)
class IpmSettings:
    """What a solve may change.

    Attributes:
        tol: optimality tolerance (scaled) and constraint-violation tolerance.
        max_iterations: iteration limit.
        max_time_s: wall-time limit, or None.
        mu_init: initial barrier parameter.
        bound_push: how far the start is pushed inside its bounds (absolute/relative).
        objective_scale: the objective is multiplied by this inside the solver (IPOPT's
            ``obj_scaling_factor``); the reported objective is unscaled.
    """

    tol: float = 1e-6
    max_iterations: int = 500
    max_time_s: float | None = None
    mu_init: float = 0.1
    bound_push: float = 1e-2
    objective_scale: float = 1.0


def _relaxed(bound: NDArray[np.float64], sign: float) -> NDArray[np.float64]:
    out = bound.astype(np.float64).copy()
    fin = np.isfinite(out)
    out[fin] += sign * BOUND_RELAX * np.maximum(1.0, np.abs(out[fin]))
    return out


def _pushed(
    x: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64], push: float
) -> NDArray[np.float64]:
    """IPOPT's projection of the start into the interior (bound_push = bound_frac)."""
    x = np.clip(x, lo, hi)
    fl, fu = np.isfinite(lo), np.isfinite(hi)
    both = fl & fu
    lo0, hi0 = np.where(fl, lo, 0.0), np.where(fu, hi, 0.0)
    width = np.where(both, hi0 - lo0, np.inf)
    pl = np.minimum(push * np.maximum(1.0, np.abs(lo0)), push * width)
    pu = np.minimum(push * np.maximum(1.0, np.abs(hi0)), push * width)
    x = np.where(fl, np.maximum(x, lo0 + pl), x)
    x = np.where(fu, np.minimum(x, hi0 - pu), x)
    mid = both & (lo0 + pl > hi0 - pu)
    return np.where(mid, 0.5 * (lo0 + hi0), x)


def _step_to_boundary(slack: NDArray[np.float64], step: NDArray[np.float64], tau: float) -> float:
    """Largest alpha <= 1 with ``slack + alpha step >= (1 - tau) slack``."""
    neg = step < 0
    if not np.any(neg):
        return 1.0
    return float(min(1.0, np.min(-tau * slack[neg] / step[neg])))


class _Problem:
    """The NLP's data for one solve: bounds, rows by kind, the stage QP pieces."""

    def __init__(self, nlp: Nlp, st: StageStructure) -> None:
        self.nlp, self.st = nlp, st
        if nlp.p_value is None:
            msg = f"solver: {nlp.label} has no parameter values"
            raise SolverError(msg)
        self.p = np.asarray(nlp.p_value, dtype=np.float64)
        lbx, ubx = np.asarray(nlp.lbx, float), np.asarray(nlp.ubx, float)
        if np.any(lbx >= ubx):
            msg = "solver: 'riccati' does not support fixed variables (lbx == ubx)"
            raise SolverError(msg)
        self.lx, self.ux = _relaxed(lbx, -1.0), _relaxed(ubx, 1.0)
        self.il, self.iu = np.isfinite(self.lx), np.isfinite(self.ux)
        lbg, ubg = np.asarray(nlp.lbg, float), np.asarray(nlp.ubg, float)
        eq = np.concatenate([st.gap_rows.reshape(-1), st.eq_rows])
        if np.any(lbg[eq] != ubg[eq]):
            msg = "solver: 'riccati': an equality row has different lower and upper bounds"
            raise SolverError(msg)
        self.target_gap = lbg[st.gap_rows]
        self.target_eq = lbg[st.eq_rows]
        rows = st.in_rows
        bounded = np.isfinite(lbg[rows]) | np.isfinite(ubg[rows])
        self.ia = np.flatnonzero(bounded)  # active inequality rows (positions in in_rows)
        self.in_rows = rows[self.ia]
        self.in_stage = st.in_stage[self.ia]
        self.sl = _relaxed(lbg[self.in_rows], -1.0)
        self.su = _relaxed(ubg[self.in_rows], 1.0)
        self.isl, self.isu = np.isfinite(self.sl), np.isfinite(self.su)
        eq_by_stage: dict[int, NDArray[np.int_]] = {}
        for k in np.unique(st.eq_stage):
            eq_by_stage[int(k)] = np.flatnonzero(st.eq_stage == k)
        self.eq_by_stage = eq_by_stage

    def add_outer(
        self, H: NDArray[np.float64], j_in: NDArray[np.float64], weight: NDArray[np.float64]
    ) -> None:
        """``H_k += sum_rows weight j j'`` over the active inequality rows of stage k."""
        if not self.in_rows.size:
            return
        sup = np.flatnonzero(np.any(j_in != 0.0, axis=0)).astype(np.int32)
        if sup.size:
            riccati_c.add_outer(H, self.in_stage, j_in[:, sup], weight, sup)

    def add_rows(
        self, h: NDArray[np.float64], j_in: NDArray[np.float64], value: NDArray[np.float64]
    ) -> None:
        """``h_k += sum_rows value j`` over the active inequality rows of stage k."""
        if self.in_rows.size:
            np.add.at(h, self.in_stage, j_in * value[:, None])

    def qp(
        self,
        blocks: Blocks,
        H: NDArray[np.float64],
        h: NDArray[np.float64],
    ) -> stage_qp.StageQp:
        """The step's stage QP from the condensed Hessian and gradient."""
        st = self.st
        g = blocks.g
        c = self.target_gap - g[st.gap_rows]
        d_all = self.target_eq - g[st.eq_rows]
        G = {k: blocks.g_eq[i] for k, i in self.eq_by_stage.items()}
        d = {k: d_all[i] for k, i in self.eq_by_stage.items()}
        return stage_qp.StageQp(
            H=H,
            h=h,
            AB=blocks.AB,
            c=np.ascontiguousarray(c),
            G=G,
            d=d,
        )


def _solve_step(
    prob: _Problem,
    blocks: Blocks,
    H: NDArray[np.float64],
    h: NDArray[np.float64],
    *,
    delta_last: float,
    regularised_last: bool,
) -> tuple[stage_qp.StageQpSolution, float, int]:
    """The QP with IPOPT's inertia correction: (solution, delta_w used, attempts).

    ``H`` is modified (``delta_w I`` is added to it).

    One change to IPOPT's rule: after an iteration that needed ``delta_w``, the first
    attempt is ``delta_w_last / 3`` instead of 0 (the planner's Hessian is indefinite in
    almost every iteration, and a failed attempt costs a whole factorisation: 13 fewer
    factorisations and 6 fewer iterations on the 12 s overtaking). ``delta_w`` so decays
    by 3 per iteration while it suffices, far below the barrier terms it is added to;
    0 is tried first again once it is below 1e-20, or after an iteration without it.
    """
    idx = np.arange(prob.st.nz)
    delta = max(DELTA_W_MIN, KAPPA_W_MINUS * delta_last) if regularised_last else 0.0
    if delta <= DELTA_W_MIN:
        delta = 0.0
    attempts = 0
    added = 0.0  # H is this iteration's own array: delta_w is added in place
    while True:
        attempts += 1
        if delta != added:
            H[:, idx, idx] += delta - added
            added = delta
        try:
            return stage_qp.solve(prob.qp(blocks, H, h)), delta, attempts
        except stage_qp.NotConvex:
            pass
        if delta == 0.0:
            delta = (
                DELTA_W_INIT if delta_last == 0.0 else max(DELTA_W_MIN, KAPPA_W_MINUS * delta_last)
            )
        else:
            delta *= KAPPA_W_PLUS_BAR if delta_last == 0.0 else KAPPA_W_PLUS
        if delta > DELTA_W_MAX:
            msg = "solver: 'riccati': the Hessian could not be regularised"
            raise SolverError(msg)


def solve_ipm(
    nlp: Nlp,
    structure: StageStructure,
    x0: NDArray[np.float64],
    settings: IpmSettings,
    *,
    progress: Callable[[ProgressInfo], None] | None = None,
    setup_time_s: float = 0.0,
) -> SolveOutcome:
    """Solve the NLP with the stage-structured interior point (module docstring).

    Args:
        nlp: the problem (stage-structured, with parameter values).
        structure: its stage structure.
        x0: initial guess.
        settings: tolerance, limits, barrier start.
        progress: called per iteration.
        setup_time_s: reported as the outcome's setup time.

    Returns:
        The outcome with the last iterate (``success`` only when converged).

    Raises:
        SolverError: the NLP does not have the structure, or the step cannot be computed.
    """
    t0 = time.perf_counter()
    st = structure
    prob = _Problem(nlp, st)
    p = prob.p
    eval_time = 0.0
    n_f = 0
    history: list[ProgressInfo] = []
    lx, ux, il, iu = prob.lx, prob.ux, prob.il, prob.iu
    sl, su, isl, isu = prob.sl, prob.su, prob.isl, prob.isu
    nz = st.nz
    push = settings.bound_push
    mu = settings.mu_init
    tol = settings.tol
    scale = float(settings.objective_scale)
    mu_min = max(1e-11, min(tol, COMPL_INF_TOL) / (KAPPA_EPS + 1.0))

    def timed(fn: Callable[..., _T], xv: NDArray[np.float64]) -> _T:
        """``fn(x, p, scale)``, its wall time added to the evaluation time."""
        nonlocal eval_time, n_f
        te = time.perf_counter()
        out = fn(xv, p, scale)
        eval_time += time.perf_counter() - te
        n_f += 1
        return out

    def timed_eval(xv: NDArray[np.float64]) -> Blocks:
        return timed(st.evaluate, xv)

    def timed_fg(xv: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        return timed(st.objective_constraints, xv)

    w = _pushed(np.asarray(x0, dtype=np.float64).reshape(-1), lx, ux, push)
    blocks = timed_eval(w)
    c_in = blocks.g[prob.in_rows]
    s = _pushed(c_in, sl, su, push)
    zl = np.where(il, 1.0, 0.0)
    zu = np.where(iu, 1.0, 0.0)
    vl = np.where(isl, 1.0, 0.0)
    vu = np.where(isu, 1.0, 0.0)
    y = np.zeros(st.ng)
    rows_eq = np.concatenate([st.gap_rows.reshape(-1), st.eq_rows])

    def slacks(wv: NDArray[np.float64], sv: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        return (
            np.where(il, wv - lx, 1.0),
            np.where(iu, ux - wv, 1.0),
            np.where(isl, sv - sl, 1.0),
            np.where(isu, su - sv, 1.0),
        )

    def barrier(fv: float, wv: NDArray[np.float64], sv: NDArray[np.float64]) -> float:
        a, b, cl, cu = slacks(wv, sv)
        if (
            min(a.min(initial=1.0), b.min(initial=1.0), cl.min(initial=1.0), cu.min(initial=1.0))
            <= 0
        ):
            return math.inf
        return fv - mu * float(
            np.log(a[il]).sum()
            + np.log(b[iu]).sum()
            + np.log(cl[isl]).sum()
            + np.log(cu[isu]).sum()
        )

    def theta_of(gv: NDArray[np.float64], sv: NDArray[np.float64]) -> float:
        gap = gv[st.gap_rows] - prob.target_gap
        eqv = gv[st.eq_rows] - prob.target_eq
        return float(np.abs(gap).sum() + np.abs(eqv).sum() + np.abs(gv[prob.in_rows] - sv).sum())

    def assign(sol: stage_qp.StageQpSolution) -> NDArray[np.float64]:
        """NLP-convention multipliers of the equality rows from a QP solution."""
        out = np.zeros(st.ng)
        out[st.gap_rows] = -sol.lam
        for k, idx in prob.eq_by_stage.items():
            out[st.eq_rows[idx]] = sol.nu[k]
        return out

    # ---- least-squares multipliers (IPOPT's constr_mult_init) --------------------------
    j_in = blocks.j_in[prob.ia]
    eye = st.identity_blocks()
    prob.add_outer(eye, j_in, np.ones(prob.in_rows.size))
    gw = blocks.grad - st.stage_view(zl - zu)
    gs = -vl + vu
    h_ls = gw.copy()
    prob.add_rows(h_ls, j_in, gs)
    qp_ls = prob.qp(blocks, eye, h_ls)
    qp_ls.c = np.zeros_like(qp_ls.c)
    qp_ls.d = {k: np.zeros_like(v) for k, v in qp_ls.d.items()}
    try:
        sol_ls = stage_qp.solve(qp_ls)
        y_ls = assign(sol_ls)
        ds_ls = np.einsum("ij,ij->i", j_in, sol_ls.z[prob.in_stage]) if j_in.size else np.zeros(0)
        y_ls[prob.in_rows] = ds_ls + gs
        if np.abs(y_ls).max(initial=0.0) <= MULT_INIT_MAX:
            y = y_ls
    except stage_qp.NotConvex:
        pass

    theta0 = theta_of(blocks.g, s)
    theta_max = 1e4 * max(1.0, theta0)
    theta_min = 1e-4 * max(1.0, theta0)
    filt: list[tuple[float, float]] = []
    delta_last = 0.0
    regularised = False
    status = "Maximum_Iterations_Exceeded"
    success = False
    iteration = 0
    f_val = blocks.f
    while True:
        g = blocks.g
        a_l, a_u, c_l, c_u = slacks(w, s)
        grad_w = st.flat(blocks.grad)
        y_in = y[prob.in_rows]
        dual_w = grad_w + blocks.jac.T @ y - zl + zu
        dual_s = -y_in - vl + vu
        primal = np.concatenate(
            [
                (g[st.gap_rows] - prob.target_gap).reshape(-1),
                g[st.eq_rows] - prob.target_eq,
                g[prob.in_rows] - s,
            ]
        )
        compl = np.concatenate(
            [zl[il] * a_l[il], zu[iu] * a_u[iu], vl[isl] * c_l[isl], vu[isu] * c_u[isu]]
        )
        n_mult = rows_eq.size + prob.in_rows.size
        n_bound = compl.size
        z_norm = float(np.abs(zl).sum() + np.abs(zu).sum() + np.abs(vl).sum() + np.abs(vu).sum())
        s_d = max(S_MAX, (float(np.abs(y).sum()) + z_norm) / max(1, n_mult + n_bound)) / S_MAX
        s_c = max(S_MAX, z_norm / max(1, n_bound)) / S_MAX
        dual_inf = max(np.abs(dual_w).max(initial=0.0), np.abs(dual_s).max(initial=0.0))
        primal_inf = float(np.abs(primal).max(initial=0.0))
        compl_inf = float(np.abs(compl).max(initial=0.0))
        viol = infeasibility(nlp, w, g)
        info = ProgressInfo(iteration, f_val / scale, viol, time.perf_counter() - t0)
        history.append(info)
        if progress is not None:
            progress(info)
        e0 = max(dual_inf / s_d, primal_inf, compl_inf / s_c)
        if e0 <= tol and viol <= tol and compl_inf <= COMPL_INF_TOL and dual_inf <= DUAL_INF_TOL:
            status, success = "Solve_Succeeded", True
            break
        if iteration >= settings.max_iterations:
            break
        if settings.max_time_s is not None and time.perf_counter() - t0 > settings.max_time_s:
            status = "Maximum_WallTime_Exceeded"
            break
        # ---- barrier update (possibly several times) -----------------------------------
        while mu > mu_min:
            e_mu = max(
                dual_inf / s_d,
                primal_inf,
                float(np.abs(compl - mu).max(initial=0.0)) / s_c,
            )
            if e_mu > KAPPA_EPS * mu:
                break
            mu = max(mu_min, min(KAPPA_MU * mu, mu**THETA_MU))
            filt.clear()
        tau = max(TAU_MIN, 1.0 - mu)
        # ---- the Newton step -----------------------------------------------------------------
        sig_w = np.where(il, zl / a_l, 0.0) + np.where(iu, zu / a_u, 0.0)
        sig_s = np.where(isl, vl / c_l, 0.0) + np.where(isu, vu / c_u, 0.0)
        gphi_w = grad_w - np.where(il, mu / a_l, 0.0) + np.where(iu, mu / a_u, 0.0)
        gphi_s = -np.where(isl, mu / c_l, 0.0) + np.where(isu, mu / c_u, 0.0)
        r_in = g[prob.in_rows] - s
        te = time.perf_counter()
        H = st.hessian(w, p, y, scale)
        eval_time += time.perf_counter() - te
        diag = st.stage_view(sig_w)
        H[:, np.arange(nz), np.arange(nz)] += diag
        j_in = blocks.j_in[prob.ia]
        prob.add_outer(H, j_in, sig_s)
        h = st.stage_view(gphi_w)
        prob.add_rows(h, j_in, sig_s * r_in + gphi_s)
        sol, delta, _ = _solve_step(
            prob, blocks, H, h, delta_last=delta_last, regularised_last=regularised
        )
        regularised = delta > 0.0
        if regularised:
            delta_last = delta
        dw = st.flat(sol.z)
        y_new = assign(sol)
        ds = (
            np.einsum("ij,ij->i", j_in, sol.z[prob.in_stage]) if j_in.size else np.zeros(0)
        ) + r_in
        y_new[prob.in_rows] = sig_s * ds + gphi_s
        dzl = np.where(il, mu / a_l - zl - zl / a_l * dw, 0.0)
        dzu = np.where(iu, mu / a_u - zu + zu / a_u * dw, 0.0)
        dvl = np.where(isl, mu / c_l - vl - vl / c_l * ds, 0.0)
        dvu = np.where(isu, mu / c_u - vu + vu / c_u * ds, 0.0)
        alpha_max = min(
            _step_to_boundary(a_l[il], dw[il], tau),
            _step_to_boundary(a_u[iu], -dw[iu], tau),
            _step_to_boundary(c_l[isl], ds[isl], tau),
            _step_to_boundary(c_u[isu], -ds[isu], tau),
        )
        alpha_z = min(
            _step_to_boundary(zl[il], dzl[il], tau),
            _step_to_boundary(zu[iu], dzu[iu], tau),
            _step_to_boundary(vl[isl], dvl[isl], tau),
            _step_to_boundary(vu[isu], dvu[isu], tau),
        )
        # ---- filter line search --------------------------------------------------------------
        theta = theta_of(g, s)
        phi = barrier(f_val, w, s)
        dphi = float(gphi_w @ dw + gphi_s @ ds)
        if dphi < 0:
            alpha_min = ALPHA_MIN_FRAC * min(
                GAMMA_THETA,
                GAMMA_PHI * theta / -dphi,
                DELTA * theta**S_THETA / (-dphi) ** S_PHI,
            )
        else:
            alpha_min = ALPHA_MIN_FRAC * GAMMA_THETA
        # IPOPT's alpha_min is 0 on a feasible iterate (theta = 0): a floor so that a line
        # search that finds nothing ends (Line_Search_Failed) instead of halving forever
        alpha_min = max(alpha_min, ALPHA_FLOOR * alpha_max)
        alpha = alpha_max
        accepted = False
        while alpha >= alpha_min or alpha == alpha_max:
            w_t = w + alpha * dw
            s_t = s + alpha * ds
            f_t, g_t = timed_fg(w_t)
            theta_t = theta_of(g_t, s_t)
            phi_t = barrier(f_t, w_t, s_t)
            if math.isfinite(phi_t) and math.isfinite(theta_t) and theta_t <= theta_max:
                in_filter = any(theta_t >= tf and phi_t >= pf for tf, pf in filt)
                if not in_filter:
                    switching = dphi < 0 and alpha * (-dphi) ** S_PHI > DELTA * theta**S_THETA
                    if theta <= theta_min and switching:
                        if phi_t <= phi + ETA_PHI * alpha * dphi:
                            accepted = True
                    elif theta_t <= (1 - GAMMA_THETA) * theta or phi_t <= phi - GAMMA_PHI * theta:
                        filt.append(((1 - GAMMA_THETA) * theta, phi - GAMMA_PHI * theta))
                        accepted = True
            if accepted:
                break
            if alpha < alpha_min:
                break
            alpha *= 0.5
        if not accepted:
            status = "Line_Search_Failed"
            break
        w, s = w_t, s_t
        y = y + alpha * (y_new - y)
        zl, zu = zl + alpha_z * dzl, zu + alpha_z * dzu
        vl, vu = vl + alpha_z * dvl, vu + alpha_z * dvu
        a_l, a_u, c_l, c_u = slacks(w, s)
        # kappa_sigma safeguard
        zl = np.where(il, np.clip(zl, mu / (KAPPA_SIGMA * a_l), KAPPA_SIGMA * mu / a_l), 0.0)
        zu = np.where(iu, np.clip(zu, mu / (KAPPA_SIGMA * a_u), KAPPA_SIGMA * mu / a_u), 0.0)
        vl = np.where(isl, np.clip(vl, mu / (KAPPA_SIGMA * c_l), KAPPA_SIGMA * mu / c_l), 0.0)
        vu = np.where(isu, np.clip(vu, mu / (KAPPA_SIGMA * c_u), KAPPA_SIGMA * mu / c_u), 0.0)
        iteration += 1
        blocks = timed_eval(w)
        f_val = blocks.f
    g_final = blocks.g
    return SolveOutcome(
        x=w,
        success=success,
        status=status,
        iterations=iteration,
        solve_time_s=time.perf_counter() - t0,
        setup_time_s=setup_time_s,
        objective=f_val / scale,
        infeasibility=infeasibility(nlp, w, g_final),
        history=history,
        evaluation_time_s=eval_time,
        objective_evaluations=n_f,
    )


__all__ = ["IpmSettings", "solve_ipm"]
