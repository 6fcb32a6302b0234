"""The real-time iteration: one Newton step of the barrier problem per control step.

Diehl's real-time iteration (RTI) for the interior point of ``riccati``: the primal-dual
point of the last control step, shifted by the step (the stages from ``m`` on, then the
end held at rest), is the start of exactly one Newton step of the barrier problem at a
fixed barrier parameter ``mu``; the multipliers (of the constraint rows, the variable
bounds and the slack bounds) are carried over between control steps with the primal
point, not recomputed. The step is the one the interior point takes
(:func:`~rms_planner.ocp.solvers.riccati.newton.newton_direction`: the inequality rows
with slacks condensed into the stage blocks, the stage QP of
:mod:`~rms_planner.ocp.solvers.riccati.stage_qp` solved with IPOPT's inertia correction),
without the barrier update, the convergence test or the filter line search:

* the primal step length is the fraction to the boundary (``tau`` = 0.995) of the
  variable and slack bounds, so every variable stays strictly inside its bounds: the
  jerks, accelerations, velocities and positions are within their limits at every step;
* the inequality rows are linearised (the rate bound is nonlinear): where the step's
  point violates a row of the NLP by more than ``tolerance``, the step is halved (at most
  :data:`MAX_BACKTRACKS` times), and then not taken at all (``alpha`` 0: the shifted
  point itself, feasible when the last solution was, by the window's terminal condition;
  its multipliers stay as they were). A point that is still infeasible is reported
  (``feasible`` False) and the caller falls back to a converged solve
  (:meth:`RealTimeIteration.initialise` from it);
* the bound multipliers take the primal-dual step with their own fraction to the boundary
  and IPOPT's ``kappa_sigma`` safeguard.

The dense pieces are built once per NLP structure; one step evaluates the derivatives
once, the Hessian once and solves one stage QP (two or more where the inertia correction
needs it), plus one objective and constraint evaluation per trial step. The caller holds
numpy's BLAS to one thread (as ``riccati`` does) around the control loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.outcome import infeasibility
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati.barrier import BarrierProblem, pushed
from rms_planner.ocp.solvers.riccati.newton import (
    Duals,
    newton_direction,
    safeguarded,
    step_bounds,
)
from rms_planner.ocp.solvers.riccati.structure import Blocks, StageStructure

TAU = 0.995
"""The fraction to the boundary of the primal and the dual step."""

MAX_BACKTRACKS = 6
"""Halvings of an infeasible step before it is reported infeasible."""

PUSH = 1e-8
"""How far a carried point is pushed inside its (relaxed) bounds, relative."""

DEFAULT_MU = 1e-7
"""The fixed barrier parameter (in the units of the scaled objective). The thesis cost of
a 1 s MPC window is of order 1e-2. The closed loop's thesis cost over the whole ride
(``mpc_oracle_1s``, back-off 0.2; what ``compare`` reports as the row's cost; measured
with ``run_receding`` on each bag) with 1e-8 / 1e-7 / 1e-6: 0.320 / 0.336 / 0.369 on
``overtaking_10mps`` (6 steps not taken with 1e-6); with 1e-8 / 1e-7: 0.653 / 0.597 on
``overtaking_18mps``, 0.659 / 0.592 on ``landing_impact``, 0.675 / 0.701 on
``double_lane_change_10mps``: each is the better one on two of these four bags."""

DELTA_DECAY = 0.9
"""The inertia correction's first attempt: this times the last step's ``delta_w``."""

DEFAULT_BACKOFF = 0.2
"""The inequality rows' bounds inside the step, tightened by this fraction of their value.
The rate bound ``|omega|^2 <= T^2`` is nonlinear: at the full step its linearisation
missed by up to 0.12 T^2 on ``overtaking_10mps``. With ``mpc_oracle_1s`` (``mu`` 1e-7;
0.2's costs are those of :data:`DEFAULT_MU` at 1e-7): on ``overtaking_10mps`` back-off
0.05 / 0.1 / 0.2 halved steps 282 / 3 / 3 times and left 30 / 0 / 0 not taken, cost
0.327 / 0.301 / 0.336. 0.1 costs less on 5 of the 6 shipped bags (0.555 on
``overtaking_18mps``, 0.582 on the landing, 8.01 against 8.12 on the 18 m/s lane change,
10.11 against 10.51 on the country road), more on the 10 m/s lane change (0.714 against
0.701), and on the country road halves 290 steps and leaves 31 not taken, where 0.2
takes every one: with 0.2 and 1 s oracle windows every step on the six bags is taken (at
most 3 halvings on a bag), none needing the converged fallback (some are left out with
the ``hold`` preview and with 3 s windows: the README's ``compare`` figures)."""


@dataclass(frozen=True)
class RtiStep:
    """One real-time iteration.

    Attributes:
        x: the new primal point (the NLP's variables).
        objective: the (unscaled) objective at ``x``.
        infeasibility: its largest constraint or bound violation.
        feasible: ``infeasibility`` within the tolerance.
        alpha: the primal step length taken (0: the shifted point, no step).
        backtracks: halvings of the step for feasibility (the last one to 0).
        regularisation: the ``delta_w`` of the inertia correction (0: none).
    """

    x: NDArray[np.float64]
    objective: float
    infeasibility: float
    feasible: bool
    alpha: float
    backtracks: int
    regularisation: float


def _in_row_shift(st: StageStructure, m: int) -> NDArray[np.int64]:
    """For each local inequality row: the row ``m`` stages later of the same rank, or -1."""
    src = np.full(st.in_rows.size, -1, dtype=np.int64)
    by_stage: dict[int, list[int]] = {}
    for i, k in enumerate(st.in_stage.tolist()):
        by_stage.setdefault(int(k), []).append(i)
    for k, rows in by_stage.items():
        later = by_stage.get(k + m, [])
        for rank, i in enumerate(rows):
            if rank < len(later):
                src[i] = later[rank]
    return src


class RealTimeIteration:
    """The primal-dual point carried from control step to control step (module docstring).

    Args:
        structure: the stage structure of the window's NLP (one per window length).
        mu: the fixed barrier parameter (scaled units).
        objective_scale: the factor on the objective inside the step.
        tolerance: the largest constraint violation of an accepted step.
        backoff: the inequality rows' bounds are tightened by this, relative, inside the
            step (the slacks' bounds; the step is accepted on the NLP's own bounds).
    """

    def __init__(
        self,
        structure: StageStructure,
        *,
        mu: float = DEFAULT_MU,
        objective_scale: float = 1.0,
        tolerance: float = 1e-6,
        backoff: float = DEFAULT_BACKOFF,
    ) -> None:
        self.st = structure
        self.backoff = float(backoff)
        self.mu, self.scale, self.tolerance = float(mu), float(objective_scale), float(tolerance)
        n_in = structure.in_rows.size
        self.w = np.zeros(structure.n_var)
        self.y = np.zeros(structure.ng)
        self.zl = np.zeros(structure.n_var)
        self.zu = np.zeros(structure.n_var)
        self.s = np.zeros(n_in)  # per local inequality row (positions in st.in_rows)
        self.vl = np.zeros(n_in)
        self.vu = np.zeros(n_in)
        self.carried = np.zeros(n_in, dtype=bool)  # the row's slack and multipliers are set
        self.delta_last = 0.0
        self.regularised = False
        self.qp_solves = 0
        self._prob: tuple[Nlp, BarrierProblem] | None = None
        self._shift_maps: dict[int, NDArray[np.int64]] = {}
        self.initialised = False

    # ---- the start ----------------------------------------------------------------------
    def initialise(self, nlp: Nlp, x: NDArray[np.float64], *, steps: int = 3) -> None:
        """Start from a primal point (a converged solve): central-path multipliers, then steps.

        The bound multipliers start at ``mu / slack``, the constraint multipliers at 0 (they
        enter the Hessian only through the nonlinear rows); ``steps`` Newton steps on this
        NLP then bring them to the step's values.
        """
        self.w = np.asarray(x, dtype=np.float64).copy()
        self.y = np.zeros(self.st.ng)
        self.zl[:] = 0.0
        self.zu[:] = 0.0
        self.carried[:] = False
        self.delta_last, self.regularised = 0.0, False
        prob = self._problem(nlp)
        self.w = pushed(self.w, prob.lx, prob.ux, PUSH)
        self._central_bound_multipliers(prob, np.ones(self.w.size, dtype=bool))
        self.initialised = True
        for _ in range(steps):
            self.step(nlp)

    def _central_bound_multipliers(self, prob: BarrierProblem, where: NDArray[np.bool_]) -> None:
        """``z = mu / slack`` at the variables ``where`` (the central path's value)."""
        a_l, a_u, _, _ = prob.slacks(self.w, np.zeros(prob.in_rows.size))
        self.zl = np.where(where, np.where(prob.il, self.mu / a_l, 0.0), self.zl)
        self.zu = np.where(where, np.where(prob.iu, self.mu / a_u, 0.0), self.zu)

    # ---- the shift ------------------------------------------------------------------------
    def shift(self, nlp: Nlp, x: NDArray[np.float64], m: int) -> None:
        """Move the point on by ``m`` stages: ``x`` the shifted primal point (the caller's).

        The multipliers of the stages ``m`` on move to the front; those of the stages
        appended at the end (held at rest) and of the last ``m + 1`` stages' bounds start
        on the central path; the end rows (rest at the end) and the start rows keep theirs.
        """
        st = self.st
        n, nz = st.n, st.nz
        prob = self._problem(nlp)
        keep = n - 1 - m  # stages 0 .. keep - 1 come from full old stages m .. n - 2
        for name in ("zl", "zu"):
            old = st.stage_view(getattr(self, name))
            new = np.zeros_like(old)
            new[:keep] = old[m : n - 1]
            setattr(self, name, st.flat(new))
        fresh = np.zeros((n, nz), dtype=bool)
        fresh[max(keep, 0) :] = True
        self.w = pushed(np.asarray(x, dtype=np.float64), prob.lx, prob.ux, PUSH)
        self._central_bound_multipliers(prob, st.flat(fresh).astype(bool))
        y = np.zeros(st.ng)
        y[st.gap_rows[:keep]] = self.y[st.gap_rows[m:]]
        y[st.eq_rows] = self.y[st.eq_rows]
        src = self._shift_maps.get(m)
        if src is None:
            src = self._shift_maps.setdefault(m, _in_row_shift(st, m))
        ok = src >= 0
        y[st.in_rows[ok]] = self.y[st.in_rows[src[ok]]]
        self.y = y
        for name in ("s", "vl", "vu"):
            old_v = getattr(self, name)
            new_v = np.zeros_like(old_v)
            new_v[ok] = old_v[src[ok]]
            setattr(self, name, new_v)
        carried = np.zeros_like(self.carried)
        carried[ok] = self.carried[src[ok]]
        self.carried = carried

    # ---- the step --------------------------------------------------------------------------
    def _slack_rows(self, prob: BarrierProblem, blocks: Blocks) -> tuple[NDArray[np.float64], ...]:
        """The slacks and their multipliers of the bounded rows (new rows: central path)."""
        ia = prob.ia
        s, vl, vu = self.s[ia], self.vl[ia], self.vu[ia]
        g_in = blocks.g[prob.in_rows]
        new = ~self.carried[ia]
        inside = np.where(prob.isl, s > prob.sl, True) & np.where(prob.isu, s < prob.su, True)
        new |= ~inside
        if np.any(new):
            s = np.where(new, pushed(g_in, prob.sl, prob.su, PUSH), s)
            _, _, c_l, c_u = prob.slacks(self.w, s)
            vl = np.where(new, np.where(prob.isl, self.mu / c_l, 0.0), vl)
            vu = np.where(new, np.where(prob.isu, self.mu / c_u, 0.0), vu)
        return s, vl, vu

    def _problem(self, nlp: Nlp) -> BarrierProblem:
        """The barrier problem of ``nlp`` with its inequality rows' bounds backed off."""
        if self._prob is not None and self._prob[0] is nlp:
            return self._prob[1]
        prob = BarrierProblem(nlp, self.st)
        b = self.backoff
        if b > 0.0:
            prob.sl = np.where(
                prob.isl, prob.sl + b * np.abs(np.where(prob.isl, prob.sl, 0.0)), prob.sl
            )
            prob.su = np.where(
                prob.isu, prob.su - b * np.abs(np.where(prob.isu, prob.su, 0.0)), prob.su
            )
        self._prob = (nlp, prob)
        return prob

    def step(self, nlp: Nlp) -> RtiStep:
        """One Newton step of the barrier problem of ``nlp`` from the carried point.

        Raises:
            SolverError: the step's QP could not be regularised.
        """
        st, mu = self.st, self.mu
        prob = self._problem(nlp)
        p, w = prob.p, self.w
        blocks = st.evaluate(w, p, self.scale)
        s, vl, vu = self._slack_rows(prob, blocks)
        slacks = prob.slacks(w, s)
        duals = (self.zl, self.zu, vl, vu)
        # the first attempt is DELTA_DECAY times the last delta_w (solve_step tries a third
        # of what it is given): the Hessian changes little from step to step
        d, delta, attempts = newton_direction(
            prob,
            blocks,
            st.hessian(w, p, self.y, self.scale),
            point=(st.flat(blocks.grad), s),
            slacks=slacks,
            duals=duals,
            mu=mu,
            delta_last=3.0 * DELTA_DECAY * self.delta_last,
            regularised_last=self.regularised,
        )
        self.regularised = delta > 0.0
        self.delta_last = delta
        self.qp_solves += attempts
        alpha, alpha_z = step_bounds(prob, slacks, duals, d, TAU)
        backtracks = 0
        while True:
            w_t = w + alpha * d.dw
            f_t, g_t = st.objective_constraints(w_t, p, 1.0)
            viol = infeasibility(nlp, w_t, g_t)
            if viol <= self.tolerance or backtracks > MAX_BACKTRACKS:
                break
            # halve; after MAX_BACKTRACKS halvings, the shifted point itself (alpha 0)
            alpha = 0.0 if backtracks == MAX_BACKTRACKS else 0.5 * alpha
            backtracks += 1
        feasible = viol <= self.tolerance
        if feasible and alpha > 0.0:
            zl, zu = duals[0] + alpha_z * d.dzl, duals[1] + alpha_z * d.dzu
            vl, vu = vl + alpha_z * d.dvl, vu + alpha_z * d.dvu
            self._take(prob, (w_t, s + alpha * d.ds, d.y, alpha), (zl, zu, vl, vu))
        return RtiStep(
            x=w_t,
            objective=f_t,
            infeasibility=viol,
            feasible=feasible,
            alpha=alpha,
            backtracks=backtracks,
            regularisation=delta,
        )

    def _take(
        self,
        prob: BarrierProblem,
        primal: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float],
        duals: Duals,
    ) -> None:
        """Move the carried point: the primal step, y towards the new multipliers, z safeguarded."""
        w, s, y_new, alpha = primal
        self.w = w
        self.y = self.y + alpha * (y_new - self.y)
        ia = prob.ia
        self.zl, self.zu, self.vl[ia], self.vu[ia] = safeguarded(prob, w, s, duals, self.mu)
        self.s[ia] = s
        self.carried[:] = False
        self.carried[ia] = True


__all__ = ["DEFAULT_MU", "MAX_BACKTRACKS", "RealTimeIteration", "RtiStep"]
