"""IPOPT's inertia correction for the Newton step of the stage-structured interior point.

The step's stage QP (:meth:`~rms_planner.ocp.solvers.riccati.barrier.BarrierProblem.qp`)
must be convex on the constraints' null space (Riccati ``Q_uu`` positive definite,
dense end blocks of the right inertia, :mod:`~rms_planner.ocp.solvers.riccati.stage_qp`);
where it is not, ``delta_w I`` is added to the stage Hessians and the QP solved again:
``delta_w`` starts at 1e-4 (a third of the last one once one has been needed) and grows
x100 (x8 once one has been needed) until the QP is convex (Wächter & Biegler 2006,
section 3.1, with IPOPT's default parameters; one change: :func:`solve_step`).

Optionally (``inertia_scaling: "curvature"``) ``delta_w diag(d)`` is added instead, ``d``
each stage variable's typical curvature in the objective (:func:`regularisation_scaling`):
the correction acts in the variables scaled to unit curvature, as ``delta_w I`` would
after such a change of variables. The thesis cost does not see the jerks (the controls),
so they get the floor, 1e-3 of the largest, instead of as much as the states: on the
braking of ``bench --case hard`` 244 iterations instead of 615 (the gain is the interior
jerks', the singular arcs: 296 with the floor on those alone), on the noisy country road
309 instead of 400 at a 10 % lower cost (another local optimum); clean references take
up to 21 more (the landing 55 -> 72, with held accelerations 58 -> 79), which is why it is
not the default.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.solvers.riccati import stage_qp
from rms_planner.ocp.solvers.riccati.barrier import BarrierProblem
from rms_planner.ocp.solvers.riccati.structure import Blocks

DELTA_W_INIT = 1e-4
DELTA_W_MAX = 1e40
DELTA_W_MIN = 1e-20
KAPPA_W_PLUS_BAR = 100.0
KAPPA_W_PLUS = 8.0
KAPPA_W_MINUS = 1.0 / 3.0
SCALING_FLOOR = 1e-3
"""The smallest component of :func:`regularisation_scaling`, relative to the largest."""


def solve_step(
    prob: BarrierProblem,
    blocks: Blocks,
    H: NDArray[np.float64],
    h: NDArray[np.float64],
    *,
    delta_last: float,
    regularised_last: bool,
    scaling: NDArray[np.float64] | None = None,
) -> tuple[stage_qp.StageQpSolution, float, int]:
    """The QP with IPOPT's inertia correction: (solution, delta_w used, attempts).

    ``H`` is modified (``delta_w I`` is added to it, or ``delta_w diag(scaling)`` with a
    per-component ``scaling`` of the stage variables, :func:`regularisation_scaling`).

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
            H[:, idx, idx] += (delta - added) if scaling is None else (delta - added) * scaling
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


def regularisation_scaling(H: NDArray[np.float64]) -> NDArray[np.float64]:
    """Per stage component, the typical size of the Hessian's diagonal, mean 1.

    The median over the stages (but the last) of ``|H_ii|``, at least
    :data:`SCALING_FLOOR` times the largest, divided by their mean; ones where the
    diagonal is zero.
    """
    d = np.median(np.abs(np.diagonal(H[:-1] if H.shape[0] > 1 else H, axis1=1, axis2=2)), axis=0)
    top = float(d.max(initial=0.0))
    if not top > 0.0 or not np.isfinite(top):
        return np.ones(H.shape[-1])
    d = np.maximum(d, SCALING_FLOOR * top)
    return d / d.mean()


__all__ = ["regularisation_scaling", "solve_step"]
