"""One Newton step of the barrier problem: the direction, its step bounds, the safeguard.

Shared by the interior point (:mod:`rms_planner.ocp.solvers.riccati.ipm`, which adds the
barrier update, the filter line search and the convergence test around it) and the
real-time iteration (:mod:`rms_planner.ocp.solvers.riccati.rti`, one step per control
step at a fixed ``mu``):

* :func:`newton_direction`: the primal-dual step of IPOPT's barrier problem at the point,
  the bound multipliers and the slacks condensed into the stage Hessians
  (``Sigma_w``, ``J' Sigma_s J``), the stage QP solved with the inertia correction
  (:func:`~rms_planner.ocp.solvers.riccati.inertia.solve_step`), then the slacks' and the
  multipliers' steps recovered from it;
* :func:`step_bounds`: the fractions to the boundary of the primal and the dual step;
* :func:`safeguarded`: IPOPT's ``kappa_sigma`` safeguard of the bound multipliers around
  ``mu / slack`` after a step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.solvers.riccati.barrier import BarrierProblem
from rms_planner.ocp.solvers.riccati.inertia import solve_step
from rms_planner.ocp.solvers.riccati.line_search import step_to_boundary
from rms_planner.ocp.solvers.riccati.structure import Blocks

KAPPA_SIGMA = 1e10
"""IPOPT's safeguard of the bound multipliers around ``mu / slack``."""

Duals = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
"""The bound multipliers ``(zl, zu, vl, vu)``: of the variables' and the slacks' bounds."""


@dataclass(frozen=True)
class Direction:
    """The Newton step of the barrier problem.

    Attributes:
        dw: the variables' step.
        ds: the slacks' step.
        y: the new constraint multipliers (the step is ``y`` minus the current ones).
        dzl, dzu, dvl, dvu: the bound multipliers' steps.
        gphi_w, gphi_s: the barrier function's gradient in w and s.
    """

    dw: NDArray[np.float64]
    ds: NDArray[np.float64]
    y: NDArray[np.float64]
    dzl: NDArray[np.float64]
    dzu: NDArray[np.float64]
    dvl: NDArray[np.float64]
    dvu: NDArray[np.float64]
    gphi_w: NDArray[np.float64]
    gphi_s: NDArray[np.float64]


def newton_direction(
    prob: BarrierProblem,
    blocks: Blocks,
    H: NDArray[np.float64],
    *,
    point: tuple[NDArray[np.float64], NDArray[np.float64]],
    slacks: tuple[NDArray[np.float64], ...],
    duals: Duals,
    mu: float,
    delta_last: float,
    regularised_last: bool,
    scaling: NDArray[np.float64] | None = None,
) -> tuple[Direction, float, int]:
    """The Newton step at a point: (direction, ``delta_w`` used, QP solves).

    Args:
        prob: the barrier problem.
        blocks: the NLP's evaluation at the point.
        H: the Lagrangian's stage Hessian blocks at the point (modified in place: the
            barrier terms and ``delta_w I`` are added to it).
        point: ``(grad_w, s)``: the flat objective gradient and the slacks of the
            bounded rows.
        slacks: the distances to the bounds at the point (``prob.slacks``).
        duals: the bound multipliers at the point.
        mu: the barrier parameter.
        delta_last: the last ``delta_w``, where the inertia correction starts
            (:func:`~rms_planner.ocp.solvers.riccati.inertia.solve_step`).
        regularised_last: the last step needed ``delta_w``.
        scaling: ``delta_w`` per stage component (``delta_w diag(scaling)``), or None
            (``delta_w I``).

    Raises:
        SolverError: the step's QP could not be regularised.
    """
    grad_w, s = point
    st = prob.st
    il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
    zl, zu, vl, vu = duals
    a_l, a_u, c_l, c_u = slacks
    nz = st.nz
    sig_w = np.where(il, zl / a_l, 0.0) + np.where(iu, zu / a_u, 0.0)
    sig_s = np.where(isl, vl / c_l, 0.0) + np.where(isu, vu / c_u, 0.0)
    gphi_w = grad_w - np.where(il, mu / a_l, 0.0) + np.where(iu, mu / a_u, 0.0)
    gphi_s = -np.where(isl, mu / c_l, 0.0) + np.where(isu, mu / c_u, 0.0)
    r_in = blocks.g[prob.in_rows] - s
    H[:, np.arange(nz), np.arange(nz)] += st.stage_view(sig_w)
    j_in = blocks.j_in[prob.ia]
    prob.add_outer(H, j_in, sig_s)
    h = st.stage_view(gphi_w)
    prob.add_rows(h, j_in, sig_s * r_in + gphi_s)
    sol, delta, attempts = solve_step(
        prob,
        blocks,
        H,
        h,
        delta_last=delta_last,
        regularised_last=regularised_last,
        scaling=scaling,
    )
    dw = st.flat(sol.z)
    y_new = prob.multipliers(sol)
    ds = (np.einsum("ij,ij->i", j_in, sol.z[prob.in_stage]) if j_in.size else np.zeros(0)) + r_in
    y_new[prob.in_rows] = sig_s * ds + gphi_s
    direction = Direction(
        dw=dw,
        ds=ds,
        y=y_new,
        dzl=np.where(il, mu / a_l - zl - zl / a_l * dw, 0.0),
        dzu=np.where(iu, mu / a_u - zu + zu / a_u * dw, 0.0),
        dvl=np.where(isl, mu / c_l - vl - vl / c_l * ds, 0.0),
        dvu=np.where(isu, mu / c_u - vu + vu / c_u * ds, 0.0),
        gphi_w=gphi_w,
        gphi_s=gphi_s,
    )
    return direction, delta, attempts


def step_bounds(
    prob: BarrierProblem,
    slacks: tuple[NDArray[np.float64], ...],
    duals: Duals,
    d: Direction,
    tau: float,
) -> tuple[float, float]:
    """The fractions to the boundary: (alpha_max of w and s, alpha_z of the multipliers)."""
    il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
    a_l, a_u, c_l, c_u = slacks
    zl, zu, vl, vu = duals
    alpha_max = min(
        step_to_boundary(a_l[il], d.dw[il], tau),
        step_to_boundary(a_u[iu], -d.dw[iu], tau),
        step_to_boundary(c_l[isl], d.ds[isl], tau),
        step_to_boundary(c_u[isu], -d.ds[isu], tau),
    )
    alpha_z = min(
        step_to_boundary(zl[il], d.dzl[il], tau),
        step_to_boundary(zu[iu], d.dzu[iu], tau),
        step_to_boundary(vl[isl], d.dvl[isl], tau),
        step_to_boundary(vu[isu], d.dvu[isu], tau),
    )
    return alpha_max, alpha_z


def safeguarded(
    prob: BarrierProblem,
    w: NDArray[np.float64],
    s: NDArray[np.float64],
    duals: Duals,
    mu: float,
) -> Duals:
    """The bound multipliers after a step, within ``kappa_sigma`` of ``mu / slack``."""
    il, iu, isl, isu = prob.il, prob.iu, prob.isl, prob.isu
    zl, zu, vl, vu = duals
    a_l, a_u, c_l, c_u = prob.slacks(w, s)
    ks = KAPPA_SIGMA
    return (
        np.where(il, np.clip(zl, mu / (ks * a_l), ks * mu / a_l), 0.0),
        np.where(iu, np.clip(zu, mu / (ks * a_u), ks * mu / a_u), 0.0),
        np.where(isl, np.clip(vl, mu / (ks * c_l), ks * mu / c_l), 0.0),
        np.where(isu, np.clip(vu, mu / (ks * c_u), ks * mu / c_u), 0.0),
    )


__all__ = ["KAPPA_SIGMA", "Direction", "Duals", "newton_direction", "safeguarded", "step_bounds"]
