"""The real-time iteration: one Newton step of the barrier problem per control step.

Diehl's real-time iteration (RTI) for the interior point of ``riccati``: the primal-dual
point of the last control step, shifted by the step (the stages from ``m`` on, then the
end held at rest), is the start of exactly one Newton step of the barrier problem at a
fixed barrier parameter ``mu``; the multipliers (of the constraint rows, the variable
bounds and the slack bounds) are carried over between control steps with the primal
point, not recomputed. The step is the one the interior point takes
(:class:`~rms_planner.ocp.solvers.riccati.barrier.BarrierProblem`: the inequality rows
with slacks condensed into the stage blocks, the stage QP of
:mod:`~rms_planner.ocp.solvers.riccati.stage_qp` solved with IPOPT's inertia correction,
:func:`~rms_planner.ocp.solvers.riccati.inertia.solve_step`), without the barrier update,
the convergence test or the filter line search:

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
from rms_planner.ocp.solvers.riccati.inertia import solve_step
from rms_planner.ocp.solvers.riccati.structure import Blocks, StageStructure

TAU = 0.995
"""The fraction to the boundary of the primal and the dual step."""

MAX_BACKTRACKS = 6
"""Halvings of an infeasible step before it is reported infeasible."""

KAPPA_SIGMA = 1e10
"""IPOPT's safeguard of the bound multipliers around ``mu / slack``."""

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


def _to_boundary(slack: NDArray[np.float64], step: NDArray[np.float64], tau: float) -> float:
    """The largest ``alpha`` in (0, 1] with ``slack + alpha step >= (1 - tau) slack``."""
    neg = step < 0.0
    if not np.any(neg):
        return 1.0
    return float(min(1.0, np.min(-tau * slack[neg] / step[neg])))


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
        il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
        zl, zu = self.zl, self.zu
        a_l, a_u, c_l, c_u = prob.slacks(w, s)
        g = blocks.g
        sig_w = np.where(il, zl / a_l, 0.0) + np.where(iu, zu / a_u, 0.0)
        sig_s = np.where(isl, vl / c_l, 0.0) + np.where(isu, vu / c_u, 0.0)
        grad_w = st.flat(blocks.grad)
        gphi_w = grad_w - np.where(il, mu / a_l, 0.0) + np.where(iu, mu / a_u, 0.0)
        gphi_s = -np.where(isl, mu / c_l, 0.0) + np.where(isu, mu / c_u, 0.0)
        r_in = g[prob.in_rows] - s
        H = st.hessian(w, p, self.y, self.scale)
        idx = np.arange(st.nz)
        H[:, idx, idx] += st.stage_view(sig_w)
        j_in = blocks.j_in[prob.ia]
        prob.add_outer(H, j_in, sig_s)
        h = st.stage_view(gphi_w)
        prob.add_rows(h, j_in, sig_s * r_in + gphi_s)
        # the first attempt is DELTA_DECAY times the last delta_w (solve_step tries a third
        # of what it is given): the Hessian changes little from step to step. solve_step
        # regularises until the QP is convex, or raises SolverError.
        sol, delta, attempts = solve_step(
            prob,
            blocks,
            H,
            h,
            delta_last=3.0 * DELTA_DECAY * self.delta_last,
            regularised_last=self.regularised,
        )
        self.regularised = delta > 0.0
        self.delta_last = delta
        self.qp_solves += attempts
        dw = st.flat(sol.z)
        y_new = prob.multipliers(sol)
        ds = (np.einsum("ij,ij->i", j_in, sol.z[prob.in_stage]) if j_in.size else r_in * 0) + r_in
        y_new[prob.in_rows] = sig_s * ds + gphi_s
        dzl = np.where(il, mu / a_l - zl - zl / a_l * dw, 0.0)
        dzu = np.where(iu, mu / a_u - zu + zu / a_u * dw, 0.0)
        dvl = np.where(isl, mu / c_l - vl - vl / c_l * ds, 0.0)
        dvu = np.where(isu, mu / c_u - vu + vu / c_u * ds, 0.0)
        alpha = min(
            _to_boundary(a_l[il], dw[il], TAU),
            _to_boundary(a_u[iu], -dw[iu], TAU),
            _to_boundary(c_l[isl], ds[isl], TAU),
            _to_boundary(c_u[isu], -ds[isu], TAU),
        )
        alpha_z = min(
            _to_boundary(zl[il], dzl[il], TAU),
            _to_boundary(zu[iu], dzu[iu], TAU),
            _to_boundary(vl[isl], dvl[isl], TAU),
            _to_boundary(vu[isu], dvu[isu], TAU),
        )
        backtracks = 0
        while True:
            w_t = w + alpha * dw
            f_t, g_t = st.objective_constraints(w_t, p, 1.0)
            viol = infeasibility(nlp, w_t, g_t)
            if viol <= self.tolerance or backtracks > MAX_BACKTRACKS:
                break
            # halve; after MAX_BACKTRACKS halvings, the shifted point itself (alpha 0)
            alpha = 0.0 if backtracks == MAX_BACKTRACKS else 0.5 * alpha
            backtracks += 1
        feasible = viol <= self.tolerance
        if feasible and alpha > 0.0:
            duals = (zl + alpha_z * dzl, zu + alpha_z * dzu, vl + alpha_z * dvl, vu + alpha_z * dvu)
            self._take(prob, (w_t, s + alpha * ds, y_new, alpha), duals)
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
        duals: tuple[NDArray[np.float64], ...],
    ) -> None:
        """Move the carried point: the primal step, y towards the new multipliers, z safeguarded."""
        w, s, y_new, alpha = primal
        zl, zu, vl, vu = duals
        mu, ks = self.mu, KAPPA_SIGMA
        self.w = w
        self.y = self.y + alpha * (y_new - self.y)
        a_l, a_u, c_l, c_u = prob.slacks(w, s)
        il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
        self.zl = np.where(il, np.clip(zl, mu / (ks * a_l), ks * mu / a_l), 0.0)
        self.zu = np.where(iu, np.clip(zu, mu / (ks * a_u), ks * mu / a_u), 0.0)
        ia = prob.ia
        self.s[ia] = s
        self.vl[ia] = np.where(isl, np.clip(vl, mu / (ks * c_l), ks * mu / c_l), 0.0)
        self.vu[ia] = np.where(isu, np.clip(vu, mu / (ks * c_u), ks * mu / c_u), 0.0)
        self.carried[:] = False
        self.carried[ia] = True


__all__ = ["DEFAULT_MU", "MAX_BACKTRACKS", "RealTimeIteration", "RtiStep"]
