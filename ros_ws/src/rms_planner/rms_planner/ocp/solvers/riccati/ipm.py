"""A primal-dual interior point for the stage-structured NLP, O(N) per iteration.

The solver ``riccati``: the algorithm is IPOPT's (Wächter & Biegler 2006) with its
default parameters, so that it reaches the same optimum on the same NLP, but its Newton
step is solved by the stage QP of :mod:`rms_planner.ocp.solvers.riccati.stage_qp` (a
Riccati recursion in C between two small dense end blocks) instead of a sparse LDL'
factorisation (MUMPS) of the whole KKT matrix:

* the NLP is the one IPOPT solves (:class:`rms_planner.ocp.problem.Nlp`: the same
  objective, constraints, exact Lagrangian Hessian and bounds), read as stages by
  :class:`rms_planner.ocp.solvers.riccati.structure.StageStructure`;
* inequality rows get slacks ``s`` (``g(x) - s = 0``, bounds on ``s``); with the
  bound multipliers they are condensed into the stage Hessians (``J' Sigma_s J``), so
  the step is an equality-constrained QP over the chain
  (:class:`~rms_planner.ocp.solvers.riccati.barrier.BarrierProblem`);
* barrier: monotone (Fiacco-McCormick) with ``mu_init`` 0.1, ``kappa_mu`` 0.2,
  ``theta_mu`` 1.5, ``kappa_eps`` 10; fraction to the boundary ``max(0.99, 1 - mu)``;
  bounds relaxed by 1e-8 relative and the start pushed inside (``bound_push``,
  ``bound_frac`` 1e-2, 1e-6 from a warm start);
* inertia correction: the step's QP must be convex on the constraints' null space
  (Riccati ``Q_uu`` positive definite, dense blocks of the right inertia), else
  ``delta_w I`` is added (1e-4 first, x100 / x8 up, /3 next time); with
  ``inertia_scaling: "curvature"`` (not IPOPT's, off by default) ``delta_w diag(d)``
  instead, ``d`` the objective's curvature per stage variable at the start
  (:func:`~rms_planner.ocp.solvers.riccati.inertia.regularisation_scaling`);
* filter line search (switching condition, Armijo on the barrier function,
  sufficient decrease of the constraint violation otherwise), backtracking by halves
  (:mod:`~rms_planner.ocp.solvers.riccati.line_search`);
* termination: the scaled optimality error of IPOPT <= ``tol``, the constraint
  violation <= ``tol``, the complementarity <= 1e-4 and the dual infeasibility <= 1
  unscaled; multipliers initialised by least squares (dropped if above 1000);
* then the certificate (not IPOPT's): where those absolute tests pass with the barrier's
  share ``sum z_i s_i / |f|`` above ``optimality_gap``, the barrier, not the objective,
  shaped the point (a cost of 1e-5 against the tolerance 1e-6); the objective is
  rescaled (:func:`_rescale`: an exact change of units of the multipliers, ``mu`` and
  ``delta_w``, by :func:`~rms_planner.ocp.outcome.rescale_factor`) and the solve goes on
  from the same primal-dual point, within the same iteration and time limits.

Not implemented (IPOPT has them): the feasibility restoration phase (a line search that
fails ends the solve with status ``Line_Search_Failed``), second-order corrections and
the watchdog; IPOPT's gradient-based NLP scaling, which acts only on gradients above 100
(the planner's objective gradients are below 6 at the start, its constraint rows below
10), so it leaves this NLP unchanged. ``objective_scale`` is IPOPT's
``obj_scaling_factor`` at the start.

One iteration of :func:`solve_ipm` is the sequence of IPOPT's ``IpoptAlgorithm``, one
function per step, all on one :class:`_State`: the optimality error and the convergence
test (:func:`_optimality`, :func:`_stop`), the barrier update (:func:`_update_barrier`),
the search direction with the inertia correction (:func:`_search_direction`), the step
bounds, the filter line search (:func:`_line_search`) and the iterate update
(:func:`_update_iterate`). The Newton step itself, its step bounds and the multipliers'
safeguard are :mod:`~rms_planner.ocp.solvers.riccati.newton`'s, shared with the
real-time iteration.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.outcome import (
    DEFAULT_OPTIMALITY_GAP,
    ProgressInfo,
    SolveOutcome,
    UnmetTest,
    failing,
    infeasibility,
    rescale_factor,
    with_unmet,
)
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati.barrier import (
    BarrierProblem,
    least_squares_multipliers,
    pushed,
)
from rms_planner.ocp.solvers.riccati.inertia import regularisation_scaling
from rms_planner.ocp.solvers.riccati.line_search import (
    Filter,
    SearchStart,
    Trial,
    filter_line_search,
)
from rms_planner.ocp.solvers.riccati.newton import (
    Direction,
    newton_direction,
    safeguarded,
    step_bounds,
)
from rms_planner.ocp.solvers.riccati.structure import Blocks, StageStructure

_T = TypeVar("_T")

S_MAX = 100.0
KAPPA_EPS = 10.0
KAPPA_MU = 0.2
THETA_MU = 1.5
TAU_MIN = 0.99
COMPL_INF_TOL = 1e-4
DUAL_INF_TOL = 1.0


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
            ``obj_scaling_factor``) at the start; the reported objective is unscaled.
        optimality_gap: the certificate of convergence: the barrier's contribution
            ``sum z_i s_i`` must be below this times ``|f|`` (both scaled), else the
            objective is rescaled (:func:`_rescale`, by
            :func:`~rms_planner.ocp.outcome.rescale_factor`) and the solve goes on; 0: none.
        inertia_scaling: ``"identity"``: IPOPT's inertia correction, ``delta_w I``;
            ``"curvature"``: ``delta_w diag(d)``, ``d`` the objective's curvature per stage
            variable at the start
            (:func:`~rms_planner.ocp.solvers.riccati.inertia.regularisation_scaling`).
    """

    tol: float = 1e-6
    max_iterations: int = 500
    max_time_s: float | None = None
    mu_init: float = 0.1
    bound_push: float = 1e-2
    objective_scale: float = 1.0
    optimality_gap: float = DEFAULT_OPTIMALITY_GAP
    inertia_scaling: str = "identity"


class _Evaluations:
    """The NLP's evaluations of one solve, timed and counted."""

    def __init__(self, st: StageStructure, p: NDArray[np.float64], scale: float) -> None:
        self.st, self.p, self.scale = st, p, scale
        self.time_s = 0.0
        self.calls = 0

    def _timed(self, fn: Callable[..., _T], xv: NDArray[np.float64]) -> _T:
        """``fn(x, p, scale)``, its wall time added to the evaluation time."""
        te = time.perf_counter()
        out = fn(xv, self.p, self.scale)
        self.time_s += time.perf_counter() - te
        self.calls += 1
        return out

    def blocks(self, xv: NDArray[np.float64]) -> Blocks:
        """Objective, constraints and first derivatives as stage blocks."""
        return self._timed(self.st.evaluate, xv)

    def objective_constraints(self, xv: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
        """Objective and constraints (a line-search trial point)."""
        return self._timed(self.st.objective_constraints, xv)

    def hessian(self, w: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        """The stage blocks of the Lagrangian's Hessian (timed, not counted)."""
        te = time.perf_counter()
        H = self.st.hessian(w, self.p, y, self.scale)
        self.time_s += time.perf_counter() - te
        return H


@dataclass
class _State:
    """The primal-dual iterate and what the algorithm carries between iterations.

    Attributes:
        w: the variables.
        s: the slacks of the bounded inequality rows.
        y: the constraint multipliers (NLP convention).
        zl, zu: the multipliers of the variable bounds.
        vl, vu: the multipliers of the slack bounds.
        blocks: the NLP's evaluation at ``w`` (its objective is scaled).
        mu: the barrier parameter.
        theta_min, theta_max: the line search's bounds on the constraint violation.
        filter: the line search's filter.
        delta_last: the last ``delta_w`` of the inertia correction.
        regularised: the last iteration needed ``delta_w``.
        iteration: iterations done.
    """

    w: NDArray[np.float64]
    s: NDArray[np.float64]
    y: NDArray[np.float64]
    zl: NDArray[np.float64]
    zu: NDArray[np.float64]
    vl: NDArray[np.float64]
    vu: NDArray[np.float64]
    blocks: Blocks
    mu: float
    theta_min: float
    theta_max: float
    filter: Filter = field(default_factory=Filter)
    delta_last: float = 0.0
    regularised: bool = False
    iteration: int = 0


def _initial_state(
    prob: BarrierProblem, ev: _Evaluations, x0: NDArray[np.float64], settings: IpmSettings
) -> _State:
    """The start pushed into the bounds, unit bound multipliers, least-squares y."""
    push = settings.bound_push
    w = pushed(np.asarray(x0, dtype=np.float64).reshape(-1), prob.lx, prob.ux, push)
    blocks = ev.blocks(w)
    c_in = blocks.g[prob.in_rows]
    s = pushed(c_in, prob.sl, prob.su, push)
    zl = np.where(prob.il, 1.0, 0.0)
    zu = np.where(prob.iu, 1.0, 0.0)
    vl = np.where(prob.isl, 1.0, 0.0)
    vu = np.where(prob.isu, 1.0, 0.0)
    y = least_squares_multipliers(prob, blocks, (zl, zu, vl, vu))
    theta0 = prob.theta(blocks.g, s)
    return _State(
        w=w,
        s=s,
        y=y,
        zl=zl,
        zu=zu,
        vl=vl,
        vu=vu,
        blocks=blocks,
        mu=settings.mu_init,
        theta_min=1e-4 * max(1.0, theta0),
        theta_max=1e4 * max(1.0, theta0),
    )


@dataclass(frozen=True)
class _Optimality:
    """The optimality measures of an iterate (IPOPT's ``E_0`` and its parts).

    Attributes:
        slacks: distances to the bounds ``(w - lx, ux - w, s - sl, su - s)``.
        grad_w: the (scaled) objective gradient.
        dual_inf: the unscaled dual infeasibility.
        primal_inf: the max violation of the equality and slack rows.
        compl: the complementarity products.
        compl_inf: their max.
        s_d, s_c: IPOPT's scaling of the dual and complementarity errors.
        viol: the max violation of the NLP's bounds (reported).
    """

    slacks: tuple[NDArray[np.float64], ...]
    grad_w: NDArray[np.float64]
    dual_inf: float
    primal_inf: float
    compl: NDArray[np.float64]
    compl_inf: float
    s_d: float
    s_c: float
    viol: float


def _optimality(prob: BarrierProblem, state: _State) -> _Optimality:
    """The optimality error's parts at the iterate."""
    st, blocks = prob.st, state.blocks
    il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
    zl, zu, vl, vu, y = state.zl, state.zu, state.vl, state.vu, state.y
    g = blocks.g
    a_l, a_u, c_l, c_u = prob.slacks(state.w, state.s)
    grad_w = st.flat(blocks.grad)
    y_in = y[prob.in_rows]
    dual_w = grad_w + blocks.jac.T @ y - zl + zu
    dual_s = -y_in - vl + vu
    primal = np.concatenate(
        [
            (g[st.gap_rows] - prob.target_gap).reshape(-1),
            g[st.eq_rows] - prob.target_eq,
            g[prob.in_rows] - state.s,
        ]
    )
    compl = np.concatenate(
        [zl[il] * a_l[il], zu[iu] * a_u[iu], vl[isl] * c_l[isl], vu[isu] * c_u[isu]]
    )
    n_bound = compl.size
    z_norm = float(np.abs(zl).sum() + np.abs(zu).sum() + np.abs(vl).sum() + np.abs(vu).sum())
    s_d = max(S_MAX, (float(np.abs(y).sum()) + z_norm) / max(1, prob.n_mult + n_bound)) / S_MAX
    s_c = max(S_MAX, z_norm / max(1, n_bound)) / S_MAX
    return _Optimality(
        slacks=(a_l, a_u, c_l, c_u),
        grad_w=grad_w,
        dual_inf=max(np.abs(dual_w).max(initial=0.0), np.abs(dual_s).max(initial=0.0)),
        primal_inf=float(np.abs(primal).max(initial=0.0)),
        compl=compl,
        compl_inf=float(np.abs(compl).max(initial=0.0)),
        s_d=s_d,
        s_c=s_c,
        viol=infeasibility(prob.nlp, state.w, g),
    )


_CONVERGED = ("Solve_Succeeded", True)


def _stop(
    opt: _Optimality, iteration: int, settings: IpmSettings, t0: float
) -> tuple[str, bool] | None:
    """The convergence test and the limits: (status, success), or None to go on."""
    if not _unmet(opt, settings):
        return _CONVERGED
    if iteration >= settings.max_iterations:
        return "Maximum_Iterations_Exceeded", False
    if settings.max_time_s is not None and time.perf_counter() - t0 > settings.max_time_s:
        return "Maximum_WallTime_Exceeded", False
    return None


def _unmet(opt: _Optimality, settings: IpmSettings) -> list[UnmetTest]:
    """IPOPT's convergence tests the iterate fails (none: converged): name, value, bound.

    The scaled optimality error ``E_0`` (its dual, primal and complementarity parts) and
    the constraint violation within ``tol``, the unscaled complementarity within 1e-4 and
    dual infeasibility within 1.
    """
    tol = settings.tol
    tests = [
        ("dual infeasibility", opt.dual_inf / opt.s_d, tol),
        ("dual infeasibility (unscaled)", opt.dual_inf, DUAL_INF_TOL),
        ("constraint violation", max(opt.primal_inf, opt.viol), tol),
        ("complementarity", opt.compl_inf / opt.s_c, tol),
        ("complementarity (unscaled)", opt.compl_inf, COMPL_INF_TOL),
    ]
    return failing(tests)


def _update_barrier(state: _State, opt: _Optimality, mu_min: float) -> float:
    """Decrease ``mu`` while the barrier problem is solved well enough (possibly twice).

    Every decrease clears the filter. Returns the fraction to the boundary ``tau``.
    """
    mu = state.mu
    while mu > mu_min:
        e_mu = max(
            opt.dual_inf / opt.s_d,
            opt.primal_inf,
            float(np.abs(opt.compl - mu).max(initial=0.0)) / opt.s_c,
        )
        if e_mu > KAPPA_EPS * mu:
            break
        mu = max(mu_min, min(KAPPA_MU * mu, mu**THETA_MU))
        state.filter.clear()
    state.mu = mu
    return max(TAU_MIN, 1.0 - mu)


def _barrier_share(opt: _Optimality, state: _State) -> float:
    """The certificate's measure: ``sum z_i s_i / |f|`` (both scaled; inf where f is 0)."""
    f = abs(state.blocks.f)
    barrier = float(opt.compl.sum())
    return barrier / f if f > 0.0 else (math.inf if barrier > 0.0 else 0.0)


def _rescale(ev: _Evaluations, state: _State, factor: float) -> None:
    """Multiply the objective by ``factor``: an exact change of units of the iterate.

    The multipliers, ``mu`` and ``delta_w`` scale with it (the point stays on the central
    path); the filter (old units) is cleared, the NLP evaluated again.
    """
    ev.scale *= factor
    for name in ("y", "zl", "zu", "vl", "vu"):
        setattr(state, name, getattr(state, name) * factor)
    state.mu *= factor
    state.delta_last *= factor
    state.filter.clear()
    state.blocks = ev.blocks(state.w)


def _search_direction(
    prob: BarrierProblem,
    ev: _Evaluations,
    state: _State,
    opt: _Optimality,
    scaling: NDArray[np.float64] | None,
) -> Direction:
    """The Newton step (:func:`~.newton.newton_direction`) at the iterate."""
    d, delta, _ = newton_direction(
        prob,
        state.blocks,
        ev.hessian(state.w, state.y),
        point=(opt.grad_w, state.s),
        slacks=opt.slacks,
        duals=(state.zl, state.zu, state.vl, state.vu),
        mu=state.mu,
        delta_last=state.delta_last,
        regularised_last=state.regularised,
        scaling=scaling,
    )
    state.regularised = delta > 0.0
    if state.regularised:
        state.delta_last = delta
    return d


def _line_search(
    prob: BarrierProblem, ev: _Evaluations, state: _State, d: Direction, alpha_max: float
) -> Trial | None:
    """The filter line search along the step (:func:`.line_search.filter_line_search`)."""
    w, s, mu = state.w, state.s, state.mu
    start = SearchStart(
        theta=prob.theta(state.blocks.g, s),
        phi=prob.barrier(state.blocks.f, w, s, mu),
        dphi=float(d.gphi_w @ d.dw + d.gphi_s @ d.ds),
        theta_min=state.theta_min,
        theta_max=state.theta_max,
        alpha_max=alpha_max,
    )

    def trial(alpha: float) -> Trial:
        w_t = w + alpha * d.dw
        s_t = s + alpha * d.ds
        f_t, g_t = ev.objective_constraints(w_t)
        return Trial(alpha, w_t, s_t, prob.theta(g_t, s_t), prob.barrier(f_t, w_t, s_t, mu))

    return filter_line_search(trial, start, state.filter)


def _update_iterate(
    prob: BarrierProblem,
    ev: _Evaluations,
    state: _State,
    d: Direction,
    *,
    accepted: Trial,
    alpha_z: float,
) -> None:
    """Take the step, safeguard the bound multipliers (kappa_sigma), evaluate the NLP."""
    state.w, state.s = accepted.w, accepted.s
    state.y = state.y + accepted.alpha * (d.y - state.y)
    zl, zu = state.zl + alpha_z * d.dzl, state.zu + alpha_z * d.dzu
    vl, vu = state.vl + alpha_z * d.dvl, state.vu + alpha_z * d.dvu
    state.zl, state.zu, state.vl, state.vu = safeguarded(
        prob, state.w, state.s, (zl, zu, vl, vu), state.mu
    )
    state.iteration += 1
    state.blocks = ev.blocks(state.w)


def _inertia_scaling(ev: _Evaluations, state: _State, kind: str) -> NDArray[np.float64] | None:
    """``delta_w``'s scaling of the stage variables (None: ``delta_w I``).

    Raises:
        SolverError: an unknown kind.
    """
    if kind == "identity":
        return None
    if kind == "curvature":  # the objective's curvature at the start
        return regularisation_scaling(ev.hessian(state.w, np.zeros_like(state.y)))
    msg = f"solver: 'riccati' has no inertia scaling {kind!r} ('identity' or 'curvature')"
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
    prob = BarrierProblem(nlp, structure)
    ev = _Evaluations(structure, prob.p, float(settings.objective_scale))
    tol = settings.tol
    mu_min = max(1e-11, min(tol, COMPL_INF_TOL) / (KAPPA_EPS + 1.0))
    state = _initial_state(prob, ev, x0, settings)
    scaling = _inertia_scaling(ev, state, settings.inertia_scaling)
    history: list[ProgressInfo] = []
    while True:
        opt = _optimality(prob, state)
        info = ProgressInfo(
            state.iteration, state.blocks.f / ev.scale, opt.viol, time.perf_counter() - t0
        )
        history.append(info)
        if progress is not None:
            progress(info)
        stop = _stop(opt, state.iteration, settings, t0)
        share = _barrier_share(opt, state)
        gap, start_scale = settings.optimality_gap, settings.objective_scale
        factor = rescale_factor(share, gap, ev.scale, start_scale) if stop == _CONVERGED else None
        if factor is not None:
            _rescale(ev, state, factor)
            opt = _optimality(prob, state)
            stop = _stop(opt, state.iteration, settings, t0)  # the limits: at least one step
            stop = None if stop == _CONVERGED else stop
        if stop is not None:
            status, success = stop
            break
        tau = _update_barrier(state, opt, mu_min)
        d = _search_direction(prob, ev, state, opt, scaling)
        duals = (state.zl, state.zu, state.vl, state.vu)
        alpha_max, alpha_z = step_bounds(prob, opt.slacks, duals, d, tau)
        accepted = _line_search(prob, ev, state, d, alpha_max)
        if accepted is None:
            status, success = "Line_Search_Failed", False
            break
        _update_iterate(prob, ev, state, d, accepted=accepted, alpha_z=alpha_z)
    share = _barrier_share(opt, state)  # at the last iterate (opt is of it)
    if not success:
        unmet = _unmet(opt, settings)
        if not unmet and 0.0 < settings.optimality_gap < share:
            unmet.append(("barrier share of the objective", share, settings.optimality_gap))
        status = with_unmet(status, unmet)
    return SolveOutcome(
        x=state.w,
        success=success,
        status=status,
        iterations=state.iteration,
        solve_time_s=time.perf_counter() - t0,
        setup_time_s=setup_time_s,
        objective=state.blocks.f / ev.scale,
        infeasibility=infeasibility(nlp, state.w, state.blocks.g),
        history=history,
        evaluation_time_s=ev.time_s,
        objective_evaluations=ev.calls,
        barrier_share=share,
        objective_scale=ev.scale,
    )


__all__ = ["IpmSettings", "solve_ipm"]
