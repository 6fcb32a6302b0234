"""The windows of a receding-horizon plan (:mod:`rms_planner.offline.receding`): data, state.

Each window's NLP is one cached structure per window length with the window's data (its
reference by the preview, the start state, the rate-bound pattern) set on it
(:class:`Windows`); a solution's stages are shifted by the step and held at rest for the
next window's start (:func:`shifted`); the committed jerks are integrated exactly from
the current state (:func:`integrate`); with the vestibular cost the vestibular model's
state is carried along the applied trajectory (:class:`Filter`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rms_planner.ocp.full import ProblemData, build_full, with_data
from rms_planner.ocp.full_layout import REST_HEAD_INPUT, FilterDynamics
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.solvers.riccati.rti import DEFAULT_BACKOFF, DEFAULT_MU
from rms_planner.ocp.stage import StageLibrary
from rms_planner.reference.preprocess import PreparedReference, rate_bounded
from rms_planner.reference.thresholds import OMEGA_THRESHOLD_RAD_S

State = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
"""``(q, qd, qdd)`` of one sample, each (7,)."""


@dataclass(frozen=True)
class WindowModel:
    """What every window shares.

    Attributes:
        library: the compiled stage functions (its layout: bounded jerk, not tuned).
        limits: the joint limits.
        filter_dynamics: the vestibular model (vestibular cost), else None.
        alpha, beta, gamma: the fixed weights.
        rate_bounds: (3,) per-axis rate bounds (``rate_bound: perception``), or None.
        tolerance: the converged solve's tolerance.
        max_iterations: the converged solve's iteration limit.
        objective_scale: the objective's factor inside the solver.
        optimality_gap: the converged solve's certificate (``optimality_gap``; None: the
            solver's default, :data:`~rms_planner.ocp.outcome.DEFAULT_OPTIMALITY_GAP`).
        inertia_scaling: the converged solve's inertia correction (``inertia_scaling``; the
            real-time iteration's step keeps ``delta_w I``).
        rti_mu: the real-time iteration's fixed barrier parameter (its scaled units).
        rti_objective_scale: the objective's factor inside the real-time iteration.
        rti_backoff: the real-time iteration's back-off of the rate bound (relative).
    """

    library: StageLibrary
    limits: JointLimits
    filter_dynamics: FilterDynamics | None
    alpha: float
    beta: float
    gamma: float
    rate_bounds: NDArray[np.float64] | None = None
    tolerance: float = 1e-6
    max_iterations: int = 500
    objective_scale: float = 1.0
    optimality_gap: float | None = None
    inertia_scaling: str = "identity"
    rti_mu: float = DEFAULT_MU
    rti_objective_scale: float = 1.0
    rti_backoff: float = DEFAULT_BACKOFF


def held_preview(prep: PreparedReference, start: int, n: int) -> PreparedReference:
    """The sample ``start`` held over ``n`` samples (the ``hold`` preview)."""

    def hold(a: Any) -> Any:
        return np.repeat(np.asarray(a)[start : start + 1], n, axis=0)

    return dataclasses.replace(
        prep,
        specific_force_head=hold(prep.specific_force_head),
        angular_velocity_head=hold(prep.angular_velocity_head),
        angular_velocity_filtered=hold(prep.angular_velocity_filtered),
        higher=hold(prep.higher),
    )


def oracle_preview(prep: PreparedReference, start: int, n: int) -> PreparedReference:
    """Samples ``start .. start + n - 1`` (the ``oracle`` preview)."""
    end = start + n
    return dataclasses.replace(
        prep,
        specific_force_head=np.asarray(prep.specific_force_head)[start:end],
        angular_velocity_head=np.asarray(prep.angular_velocity_head)[start:end],
        angular_velocity_filtered=np.asarray(prep.angular_velocity_filtered)[start:end],
        higher=np.asarray(prep.higher)[start:end],
    )


class Windows:
    """The window NLPs (one structure per length) and the state carried between them."""

    def __init__(
        self,
        prep: PreparedReference,
        perceived: NDArray[np.float64] | None,
        model: WindowModel,
        preview: str,
    ) -> None:
        self.prep, self.perceived, self.model, self.preview = prep, perceived, model, preview
        self.layout = model.library.layout
        bounds = (
            np.asarray([OMEGA_THRESHOLD_RAD_S])
            if model.rate_bounds is None
            else np.asarray(model.rate_bounds)
        )
        self.applies = rate_bounded(prep.angular_velocity_filtered, bounds)
        self.structures: dict[int, Nlp] = {}

    def data(
        self, start: int, n: int, state: State, filter_offset: NDArray[np.float64] | None
    ) -> ProblemData:
        """The window's reference (by its preview), start state and rate-bound pattern."""
        m, held = self.model, self.preview == "hold"
        prep = held_preview(self.prep, start, n) if held else oracle_preview(self.prep, start, n)
        perceived = None
        if self.perceived is not None:
            p = self.perceived
            perceived = np.repeat(p[start : start + 1], n, axis=0) if held else p[start : start + n]
        applies = np.ones((n, self.applies.shape[1]), dtype=bool)
        if not held:
            applies = self.applies[start : start + n]
        return ProblemData(
            prep=prep,
            alpha=m.alpha,
            beta=m.beta,
            gamma=m.gamma,
            q_start=state[0],
            perceived_reference=perceived,
            rate_bounds=m.rate_bounds,
            qd_start=state[1],
            qdd_start=state[2],
            filter_start=filter_offset,
            rate_applies=applies,
        )

    def nlp(self, data: ProblemData) -> Nlp:
        """The window's NLP: the cached structure of its length with this data.

        The start state's own bounds are dropped (its rows fix it; the committed state
        may lie on a bound to rounding). They are found by the layout's stage slices:
        ``build_full`` without a control basis orders the variables stage by stage
        (``Nlp.stage_sizes`` is the layout's ``(nx, nz)``), so stage 0's ``q``, ``qd`` and
        ``a`` are those slices of the vector's first ``nz`` entries.
        """
        n = data.prep.n_samples
        base = self.structures.get(n)
        if base is None:
            m = self.model
            built = build_full(
                data,
                m.limits,
                m.library,
                optimise_start=False,
                filter_dynamics=m.filter_dynamics,
            )
            lay = self.layout
            lbx, ubx = built.lbx.copy(), built.ubx.copy()
            for part in (lay.q, lay.qd, lay.a):
                lbx[part] = -np.inf
                ubx[part] = np.inf
            base = dataclasses.replace(built, lbx=lbx, ubx=ubx)
            self.structures[n] = base
        return with_data(base, data)


def stages(x: NDArray[np.float64], n: int, nx: int, nz: int) -> NDArray[np.float64]:
    """(n, nz) stage variables of a variable vector (the last stage's control 0)."""
    z = np.zeros((n, nz))
    z[: n - 1] = x[: (n - 1) * nz].reshape(n - 1, nz)
    z[n - 1, :nx] = x[(n - 1) * nz : (n - 1) * nz + nx]
    return z


def flat(z: NDArray[np.float64], nx: int) -> NDArray[np.float64]:
    """The variable vector of (n, nz) stage variables."""
    return np.concatenate([z[:-1].reshape(-1), z[-1, :nx]])


def shifted(z_prev: NDArray[np.float64], m: int, n: int, nx: int) -> NDArray[np.float64]:
    """The previous stages from ``m`` on, then held at rest at the last state: (n, nz)."""
    keep = z_prev.shape[0] - m
    z = np.zeros((n, z_prev.shape[1]))
    z[:keep] = z_prev[m:]
    z[keep - 1, nx:] = 0.0
    z[keep:, :nx] = z_prev[-1, :nx]
    return z


def integrate(state: State, jerk: NDArray[np.float64], dt: float) -> State:
    """The triple integrator from ``state`` under the jerks (m, 7): the m states after it."""
    q, qd, a = (np.array(v, dtype=np.float64) for v in state)
    m = jerk.shape[0]
    out = np.empty((3, m, q.size))
    for k in range(m):
        u = jerk[k]
        q = q + dt * qd + dt * dt / 2.0 * a + dt**3 / 6.0 * u
        qd = qd + dt * a + dt * dt / 2.0 * u
        a = a + dt * u
        out[0, k], out[1, k], out[2, k] = q, qd, a
    return out[0], out[1], out[2]


class Filter:
    """The vestibular model's state along the applied trajectory (vestibular cost)."""

    def __init__(self, library: StageLibrary, fd: FilterDynamics, q0: NDArray[np.float64]) -> None:
        assert library.head is not None and library.rest is not None
        self.library, self.fd = library, fd
        self.v = self.rest_state(q0)

    def rest_state(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """The steady state of resting in pose ``q``."""
        assert self.library.rest is not None
        z = np.zeros(self.library.layout.nz)
        z[self.library.layout.q] = q
        f_rest = np.asarray(self.library.rest(z)).reshape(-1)
        y_rest = np.concatenate([f_rest, np.zeros(3)]) - REST_HEAD_INPUT
        return np.asarray(self.fd.steady @ y_rest, dtype=np.float64)

    def advance(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Move the state over the stages ``z`` (m, nz): ``v+ = A v + B (y(z) - y_rest)``.

        Returns:
            (m, n_filter) the state at each of the stages (before its step).
        """
        assert self.library.head is not None
        y = np.asarray(self.library.head.map(z.shape[0])(z.T)).T - REST_HEAD_INPUT
        before = np.empty((z.shape[0], self.v.size))
        for k in range(z.shape[0]):
            before[k] = self.v
            self.v = self.fd.a @ self.v + self.fd.b @ y[k]
        return before


__all__ = [
    "Filter",
    "State",
    "WindowModel",
    "Windows",
    "flat",
    "held_preview",
    "integrate",
    "oracle_preview",
    "shifted",
    "stages",
]
