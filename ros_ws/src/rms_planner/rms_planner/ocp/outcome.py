"""What every solver of :mod:`rms_planner.ocp` shares: its outcome, progress, settings.

The dispatch (:mod:`rms_planner.ocp.solve`), the CasADi solvers
(:mod:`rms_planner.ocp.solvers.casadi`) and the stage-structured interior point
(:mod:`rms_planner.ocp.solvers.riccati`) report through these types, so that none of
them imports another.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.problem import Nlp


@dataclass(frozen=True)
class ProgressInfo:
    """One solver iteration, as published by the planner node.

    Attributes:
        iteration: iteration count (0 = the initial point).
        objective: objective value at the iterate.
        infeasibility: max constraint violation (constraints and bounds) at the iterate.
        elapsed_s: wall time since the solve started, s.
    """

    iteration: int
    objective: float
    infeasibility: float
    elapsed_s: float


@dataclass
class SolveOutcome:
    """What a solver run produced.

    Attributes:
        x: the last iterate (the solution when ``success``).
        success: the solver reported convergence.
        status: the solver's return status text; where the solve did not converge, followed
            by the convergence tests its last iterate fails (:func:`with_unmet`).
        iterations: iterations taken.
        solve_time_s: wall time of the solve, s.
        setup_time_s: wall time to create the solver (derivative functions, structure), s.
        evaluation_time_s: the part of ``solve_time_s`` spent evaluating the NLP functions
            (objective, constraints and their derivatives, CasADi's ``t_wall_nlp_*``
            statistics); the rest is the solver's own work, mostly its linear algebra.
        objective: objective at ``x``.
        infeasibility: max constraint violation at ``x``.
        history: progress of every reported iteration.
        objective_evaluations: calls of the objective (CasADi's ``n_call_nlp_f``; 0 if
            the solver does not count them).
        barrier_share: the certificate at ``x``: the barrier's contribution
            ``sum z_i s_i`` over ``|f|`` (riccati: the products; IPOPT: the bound count
            times the final ``mu``, their value on the central path), or None (FATROP).
        objective_scale: the factor on the objective the solve ended with (after the
            rescalings of the certificate, :data:`DEFAULT_OPTIMALITY_GAP`).
        lam_x, lam_g: the bound and constraint multipliers at ``x`` (IPOPT; the warm
            restart of the certificate), or None.
    """

    x: NDArray[np.float64]
    success: bool
    status: str
    iterations: int
    solve_time_s: float
    setup_time_s: float
    objective: float
    infeasibility: float
    history: list[ProgressInfo] = field(default_factory=list)
    evaluation_time_s: float = 0.0
    objective_evaluations: int = 0
    barrier_share: float | None = None
    objective_scale: float = 1.0
    lam_x: NDArray[np.float64] | None = None
    lam_g: NDArray[np.float64] | None = None


def infeasibility(nlp: Nlp, x: NDArray[np.float64], g: NDArray[np.float64]) -> float:
    """Max violation of the constraint and variable bounds at an iterate."""
    viol = [
        np.max(np.maximum(nlp.lbg - g, 0.0), initial=0.0),
        np.max(np.maximum(g - nlp.ubg, 0.0), initial=0.0),
        np.max(np.maximum(nlp.lbx - x, 0.0), initial=0.0),
        np.max(np.maximum(x - nlp.ubx, 0.0), initial=0.0),
    ]
    return float(max(viol))


WARM_START_IPOPT: dict[str, float | str] = {
    "mu_init": 1e-5,
    "bound_push": 1e-6,
    "bound_frac": 1e-6,
    "warm_start_init_point": "yes",
}
"""IPOPT options for a start near the solution: a small initial barrier parameter keeps
the interior point from being pushed far off a good guess (multipliers start at zero).
1e-5 rather than 1e-4: from a supplied optimum, 1e-4 needed more iterations than the cold
start (35 against 33 on the tests' lateral pulse). ``riccati`` takes the same ``mu_init``
and ``bound_push`` from a warm start."""


UnmetTest = tuple[str, float, float]
"""One convergence test a solve did not pass at its last iterate: (name, value, bound)."""


def failing(tests: list[UnmetTest]) -> list[UnmetTest]:
    """The tests whose value is not within its bound (a NaN value fails)."""
    return [t for t in tests if not t[1] <= t[2]]


def with_unmet(status: str, unmet: list[UnmetTest]) -> str:
    """The status of a solve that did not converge, with the tests its last iterate fails.

    ``Maximum_Iterations_Exceeded: dual infeasibility 3.10e-03 > 1.00e-06; complementarity
    2.00e-05 > 1.00e-06`` (the solver's own status unchanged where every test passes, or
    none could be evaluated).
    """
    if not unmet:
        return status
    parts = "; ".join(f"{name} {value:.2e} > {bound:.2e}" for name, value, bound in unmet)
    return f"{status}: {parts}"


DEFAULT_OPTIMALITY_GAP = 0.0
"""The certificate's default bound on the barrier's share ``sum z_i s_i / |f|`` of the
objective at a solution (riccati and IPOPT; the option ``optimality_gap``): 0, no
certificate, the absolute tests alone, until a corrector makes the converged solve cheap.
Where the absolute tolerance 1e-6 meets a cost of order 1e-5 the share at convergence is
~190: the barrier, not the cost, shapes the point (overtaking 12 s stops at 2.726e-5, the
optimum is 8.495e-6). ``optimality_gap: 1`` rescales until the share is at most 1 and ends
within 3e-4 of the tight setting's cost, but at 165 iterations instead of 35 there and 419
instead of 35 on the 10-minute ride (measured with ``bench``), which is why it is not the
default. The share overstates the distance to the optimum (inactive bounds count ``mu``
each); asking for 0.1 rescales twice, 903 iterations instead of 165 for 0.1 %."""

AUTO_SCALE_MAX = 1e8
"""The rescalings of the certificate multiply the objective by at most this in all (an
objective near 0 has no relative gap to certify)."""

RESCALE_MAX = 1e6
RESCALE_OVERSHOOT = 50.0
"""One rescaling multiplies the objective by 50 times the certificate's shortfall, at most
1e6 (overtaking 12 s: 9.5e3, 165 iterations, cost 8.497e-6; 10 times: 1.9e3, 120
iterations, 8.512e-6, 0.2 % above the tight setting's local optimum)."""


def rescale_factor(share: float, gap: float, scale: float, start_scale: float) -> float | None:
    """The factor for the objective where the certificate fails, else None.

    Args:
        share: the barrier's share ``sum z_i s_i / |f|`` at a point the absolute tests
            accept (``inf`` where ``f == 0``).
        gap: the certificate's bound (``optimality_gap``); 0: none.
        scale: the objective's factor now.
        start_scale: the factor the solve started with.

    Returns:
        :data:`RESCALE_OVERSHOOT` times the shortfall ``share / gap`` (the share falls
        about in proportion to the factor once ``mu`` is at its floor again), at most
        :data:`RESCALE_MAX` and what is left of :data:`AUTO_SCALE_MAX`; None when the
        share is within the bound, or less than a factor 2 is left.
    """
    if gap <= 0.0 or share <= gap:
        return None
    left = AUTO_SCALE_MAX * start_scale / scale
    factor = min(RESCALE_MAX, RESCALE_OVERSHOOT * share / gap, left)
    return factor if factor >= 2.0 else None


__all__ = [
    "AUTO_SCALE_MAX",
    "DEFAULT_OPTIMALITY_GAP",
    "WARM_START_IPOPT",
    "ProgressInfo",
    "SolveOutcome",
    "UnmetTest",
    "failing",
    "infeasibility",
    "rescale_factor",
    "with_unmet",
]
