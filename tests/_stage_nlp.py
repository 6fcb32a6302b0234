"""Small hand-built stage-structured NLPs for the solver tests: one constructor.

Each test writes its own objective and rows over stage-ordered variables
``[x_0, u_0, x_1, u_1, ..., x_N-1]``; :func:`stage_nlp` derives the gradient, Jacobian
and Lagrangian Hessian functions the solvers take and fills the layout fields that the
planner's NLPs carry (unused by the solvers on these problems).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from rms_planner.ocp.problem import Nlp


def stage_nlp(
    x: ca.MX,
    f: ca.MX,
    g: ca.MX,
    *,
    sizes: tuple[int, int, int],
    bounds: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    equality: list[bool],
    start_row: int,
    label: str,
    gradient_offset: float = 0.0,
) -> Nlp:
    """The NLP ``min f(x) s.t. lbg <= g(x) <= ubg, lbx <= x <= ubx`` on N stages.

    Args:
        x: the variables (MX column, stage-ordered).
        f: the objective.
        g: the constraint rows.
        sizes: (N, nx, nz).
        bounds: (lbx, ubx, lbg, ubg).
        equality: per row, True for equalities.
        start_row: the row of ``x_0 = start``.
        label: the NLP's label (and its functions' prefix).
        gradient_offset: added to the gradient function only (an inconsistent
            gradient, for the line-search exit).
    """
    n, nx, nz = sizes
    lbx, ubx, lbg, ubg = bounds
    p = ca.MX.sym("p", 1)
    lam_f, lam_g = ca.MX.sym("lam_f", 1), ca.MX.sym("lam_g", g.numel())
    hess = ca.triu(ca.hessian(lam_f * f + ca.dot(lam_g, g), x)[0])
    grad = ca.gradient(f, x) + gradient_offset
    return Nlp(
        x=x,
        p=p,
        f=f,
        g=g,
        grad_f=ca.Function(f"{label}_grad_f", [x, p], [f, grad]),
        jac_g=ca.Function(f"{label}_jac_g", [x, p], [g, ca.jacobian(g, x)]),
        hess_lag=ca.Function(f"{label}_hess", [x, p, lam_f, lam_g], [hess]),
        lbx=lbx,
        ubx=ubx,
        lbg=lbg,
        ubg=ubg,
        equality=equality,
        unpack=lambda xv: ((xv, xv, xv), 1.0, 1.0),
        pack=lambda traj, a, b: np.asarray(traj[0]),
        label=label,
        stage_structure=True,
        n_free=int(x.numel()),
        coefficients=lambda xv: np.zeros((0, 1)),
        start_rows=np.array([start_row]),
        rate_rows=np.zeros((n - 1, 0), dtype=int),
        rate_stages=np.zeros(0, dtype=int),
        n_samples=n,
        p_value=np.zeros(1),
        stage_sizes=(nx, nz),
    )
