"""The NLP as the interior point of :mod:`~rms_planner.ocp.solvers.riccati.ipm` sees it.

:class:`BarrierProblem` holds, for one solve, what IPOPT derives from the NLP before its
first iteration: the bounds relaxed by 1e-8 relative (:func:`relaxed`), the constraint
rows by kind (gap and local equality rows, bounded inequality rows with a slack ``s``,
``g(x) - s = 0``), and the pieces every iteration is built from: the slacks of the
bounds, the barrier function ``phi``, the constraint violation ``theta``, the
condensation of the inequality rows into the stage blocks and the step's stage QP
(:mod:`~rms_planner.ocp.solvers.riccati.stage_qp`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati import clib as riccati_c
from rms_planner.ocp.solvers.riccati import stage_qp
from rms_planner.ocp.solvers.riccati.structure import Blocks, StageStructure

BOUND_RELAX = 1e-8
"""IPOPT's ``bound_relax_factor``: finite bounds are moved out by this, relative."""

MULT_INIT_MAX = 1e3
"""IPOPT's ``constr_mult_init_max``: least-squares multipliers above it are dropped."""

_Slacks = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def relaxed(bound: NDArray[np.float64], sign: float) -> NDArray[np.float64]:
    """The bounds moved by ``sign`` :data:`BOUND_RELAX` ``max(1, |bound|)`` (finite ones)."""
    out = bound.astype(np.float64).copy()
    fin = np.isfinite(out)
    out[fin] += sign * BOUND_RELAX * np.maximum(1.0, np.abs(out[fin]))
    return out


def pushed(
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


class BarrierProblem:
    """The NLP's data for one solve: bounds, rows by kind, the stage QP pieces.

    Attributes:
        nlp: the problem.
        st: its stage structure.
        p: the parameter values.
        lx, ux: relaxed variable bounds; ``il``, ``iu`` where they are finite.
        ia: the bounded inequality rows (positions in ``st.in_rows``); ``in_rows`` their
            rows of g, ``in_stage`` their stages.
        sl, su: relaxed bounds of their slacks; ``isl``, ``isu`` where they are finite.
        target_gap, target_eq: the values of the gap and local equality rows.
        eq_by_stage: stage -> positions of its local equality rows in ``st.eq_rows``.
        n_mult: equality and inequality rows (the multipliers of the scaled dual error).
    """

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
        self.lx, self.ux = relaxed(lbx, -1.0), relaxed(ubx, 1.0)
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
        self.sl = relaxed(lbg[self.in_rows], -1.0)
        self.su = relaxed(ubg[self.in_rows], 1.0)
        self.isl, self.isu = np.isfinite(self.sl), np.isfinite(self.su)
        eq_by_stage: dict[int, NDArray[np.int_]] = {}
        for k in np.unique(st.eq_stage):
            eq_by_stage[int(k)] = np.flatnonzero(st.eq_stage == k)
        self.eq_by_stage = eq_by_stage
        self.n_mult = int(eq.size + self.in_rows.size)

    def slacks(self, w: NDArray[np.float64], s: NDArray[np.float64]) -> _Slacks:
        """Distances to the bounds: ``w - lx``, ``ux - w``, ``s - sl``, ``su - s`` (1 if none)."""
        return (
            np.where(self.il, w - self.lx, 1.0),
            np.where(self.iu, self.ux - w, 1.0),
            np.where(self.isl, s - self.sl, 1.0),
            np.where(self.isu, self.su - s, 1.0),
        )

    def barrier(self, f: float, w: NDArray[np.float64], s: NDArray[np.float64], mu: float) -> float:
        """The barrier function ``f - mu sum log(slacks)``; inf outside the bounds."""
        a, b, cl, cu = self.slacks(w, s)
        if (
            min(a.min(initial=1.0), b.min(initial=1.0), cl.min(initial=1.0), cu.min(initial=1.0))
            <= 0
        ):
            return math.inf
        return f - mu * float(
            np.log(a[self.il]).sum()
            + np.log(b[self.iu]).sum()
            + np.log(cl[self.isl]).sum()
            + np.log(cu[self.isu]).sum()
        )

    def theta(self, g: NDArray[np.float64], s: NDArray[np.float64]) -> float:
        """The constraint violation: the 1-norm of the equality and slack residuals."""
        st = self.st
        gap = g[st.gap_rows] - self.target_gap
        eqv = g[st.eq_rows] - self.target_eq
        return float(np.abs(gap).sum() + np.abs(eqv).sum() + np.abs(g[self.in_rows] - s).sum())

    def multipliers(self, sol: stage_qp.StageQpSolution) -> NDArray[np.float64]:
        """NLP-convention multipliers of the equality rows from a QP solution."""
        st = self.st
        out = np.zeros(st.ng)
        out[st.gap_rows] = -sol.lam
        for k, idx in self.eq_by_stage.items():
            out[st.eq_rows[idx]] = sol.nu[k]
        return out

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


def least_squares_multipliers(
    prob: BarrierProblem,
    blocks: Blocks,
    bound_multipliers: tuple[NDArray[np.float64], ...],
) -> NDArray[np.float64]:
    """IPOPT's ``constr_mult_init``: y by least squares, zero if above 1000 or singular."""
    st = prob.st
    zl, zu, vl, vu = bound_multipliers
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
    except stage_qp.NotConvex:
        return np.zeros(st.ng)
    y_ls = prob.multipliers(sol_ls)
    ds_ls = np.einsum("ij,ij->i", j_in, sol_ls.z[prob.in_stage]) if j_in.size else np.zeros(0)
    y_ls[prob.in_rows] = ds_ls + gs
    if np.abs(y_ls).max(initial=0.0) <= MULT_INIT_MAX:
        return y_ls
    return np.zeros(st.ng)


__all__ = [
    "BOUND_RELAX",
    "MULT_INIT_MAX",
    "BarrierProblem",
    "least_squares_multipliers",
    "pushed",
    "relaxed",
]
