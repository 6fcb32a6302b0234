"""Receding-horizon planning: the offline problem solved window by window (issue 23).

At each step the same OCP as the offline plan (:mod:`rms_planner.ocp.full`: the triple
integrator, the jerk, acceleration, velocity and position limits, the rate bound, either
cost) is solved over a window of ``W`` samples starting from the current state
``(q, qd, qdd)`` (and, with the vestibular cost, the vestibular model's state), by
``riccati`` started from the previous window's solution shifted by the step. Its
first ``m`` jerks are applied (integrated exactly from the current state: the applied
trajectory is a triple integrator's, its jerk within the limits as every interior-point
iterate is inside its bounds), the window moves on by ``m`` samples, and so on; the last
window ends at the ride's end and is applied whole.

**Terminal condition.** Every window ends at rest, ``qd = qdd = 0`` at its last sample,
within the limits: the end rows the full OCP has anyway. It keeps every window feasible:
the previous window's solution from sample ``m`` on, held at rest for the ``m`` samples
beyond its end, satisfies every constraint of the next window (the dynamics, the limits,
the rest at the end, and the rate bound, which is 0 at rest), as long as the rate
bound's pattern of a sample is the same in both windows. It is with the ``oracle``
preview (the pattern of the true reference); with ``hold`` the future pattern is
unknown and the bound applies at every sample of the window (the conservative choice
that keeps the argument). :attr:`RecedingRun.end_rest` records each window's rest at
its end and :attr:`RecedingRun.infeasibility` each solution's constraint violation.

**Previews.** ``oracle``: the window sees the reference's true future (what an
offline-known ride gives); ``hold``: the current sample held over the window (no
preview: the online case).

**Modes.** ``converged``: each window solved to the tolerance (the first from rest as a
cold start, as the full-horizon plan starts, the others from the shifted solution, warm
where the step is short against the window, :data:`WARM_STEP_SHARE`). ``rti``: Diehl's
real-time iteration (:mod:`rms_planner.ocp.solvers.riccati.rti`): the first window is
solved to the tolerance (the iteration's start), then every control step takes exactly
one Newton step of the barrier problem (fixed ``mu``, :attr:`WindowModel.rti_mu`) from
the previous step's primal-dual point shifted by the step, its multipliers carried over;
the last window (the rest of the ride, applied whole) is solved to the tolerance. The
step stays strictly inside the variable bounds (fraction to the boundary); the nonlinear
rate bound is backed off inside the step (:attr:`WindowModel.rti_backoff`) and a step
that still violates it is halved, and at last not taken (the shifted previous solution,
feasible by the terminal condition, counted in :attr:`RecedingRun.zero_steps`). Only
where even that point violates a constraint by more than :data:`FEASIBILITY_TOLERANCE`
is the step finished by the converged solve (:attr:`RecedingRun.fallbacks`). numpy's
BLAS is held to one thread once around the loop.

Memory is bounded by the window: one NLP structure per window length (at most two, the
window and the last one), built once and reused with each window's reference and start
state as its data (:func:`rms_planner.ocp.full.with_data`), so ``riccati``'s stage
structure is cached across windows (:mod:`rms_planner.ocp.solve`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from rms_common.constants import KUKA_PERIOD_S
from threadpoolctl import threadpool_limits

from rms_planner.errors import SolverError
from rms_planner.ocp.full import ProblemData, stage_data
from rms_planner.ocp.full_layout import FilterDynamics
from rms_planner.ocp.outcome import ProgressInfo, SolveOutcome
from rms_planner.ocp.problem import JointLimits, Nlp
from rms_planner.ocp.solve import solve_nlp
from rms_planner.ocp.solvers.riccati.rti import RealTimeIteration
from rms_planner.ocp.solvers.riccati.solver import stage_structure
from rms_planner.ocp.stage import StageLibrary
from rms_planner.offline.horizon import MODES, PREVIEWS, check_choice, check_step, samples
from rms_planner.offline.horizon import check_window as check_window_length
from rms_planner.offline.options import PlannerOptions
from rms_planner.offline.receding_windows import (
    Filter,
    State,
    WindowModel,
    Windows,
    flat,
    integrate,
    shifted,
    stages,
)
from rms_planner.perception import PerceptionSet, discretise
from rms_planner.reference.preprocess import PreparedReference

FEASIBILITY_TOLERANCE = 1e-6
"""The largest constraint violation of a window's solution counted as feasible."""

WARM_STEP_SHARE = 0.1
"""A window is solved warm (``riccati``'s warm-start ``mu`` and push) from the shifted
solution when the step is at most this share of the window (MPC: one sample of a 1 s
window); otherwise cold from the shifted solution, as most of the window is new (held at
rest): on ``horizon_120s`` with 60 s windows committing 30 s, warm windows took 44 and 52
iterations against 35 for the cold first one (21.2 s, +2.9 % over the full-horizon
cost), cold ones 44 and 41 (15.0 s, +1.2 %); with ``objective_scale: 1e4`` warm windows
stopped at the 500-iteration limit at 260 times the full horizon's cost, cold ones
(at the limit too) within 0.2 % of it."""


@dataclass(frozen=True)
class RecedingSettings:
    """How the horizon recedes.

    Attributes:
        window_s: the window, s.
        step_s: the part of each window applied, s (one 12 ms sample for MPC).
        preview: ``"oracle"`` or ``"hold"`` (module docstring).
        mode: ``"converged"`` or ``"rti"``.
    """

    window_s: float
    step_s: float
    preview: str = "oracle"
    mode: str = "converged"

    def check(self, limits: JointLimits) -> None:
        """Check the settings before anything is solved.

        Raises:
            OptionsError: naming ``window_s`` (shorter than the time to stop), ``step_s``
                (longer than the window), ``preview`` or ``mode`` (unknown).
        """
        check_choice("preview", self.preview, PREVIEWS)
        check_choice("mode", self.mode, MODES)
        window = check_window_length(self.window_s, limits.qdd_max, limits.qddd_max, "window_s")
        check_step(self.step_s, window, "step_s")


@dataclass
class RecedingRun:
    """The applied trajectory and the account of every window.

    Attributes:
        q, qd, qdd: (N, 7) the applied trajectory (a triple integrator's, from rest).
        step_times_s: wall time of each window (its data, warm start and solve), s.
        iterations: interior-point iterations of each window.
        infeasibility: each window's solution's largest constraint violation.
        end_rest: each window's solution's largest ``|qd|``, ``|qdd|`` at its end.
        converged: each window's solve converged (RTI: the fallback's, else False).
        fallbacks: RTI steps finished by the converged solve.
        zero_steps: RTI steps not taken (still infeasible after their halvings: the
            shifted previous solution applied).
        backtracks: halvings of RTI steps for feasibility.
        statuses: the solver statuses seen.
        nlp: the last window's NLP (its size is what was solved per window).
        window_samples: W; ``step_samples``: m.
        weights: (alpha, beta).
        setup_time_s: the time outside the windows (structures built in them count there).
        history: one progress record per window.
        objective: the full-horizon problem's objective at the applied trajectory.
    """

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    step_times_s: NDArray[np.float64]
    iterations: NDArray[np.int_]
    infeasibility: NDArray[np.float64]
    end_rest: NDArray[np.float64]
    converged: NDArray[np.bool_]
    fallbacks: int
    statuses: set[str]
    nlp: Nlp
    window_samples: int
    step_samples: int
    weights: tuple[float, float] = (0.3, 0.3)
    setup_time_s: float = 0.0
    history: list[ProgressInfo] = field(default_factory=list)
    objective: float = 0.0
    zero_steps: int = 0
    backtracks: int = 0

    @property
    def n_windows(self) -> int:
        """The windows solved."""
        return int(self.step_times_s.size)

    @property
    def feasible(self) -> bool:
        """Every window's solution within :data:`FEASIBILITY_TOLERANCE`, ending at rest."""
        return bool(
            np.all(self.infeasibility <= FEASIBILITY_TOLERANCE)
            and np.all(self.end_rest <= FEASIBILITY_TOLERANCE)
        )

    def as_solve(self, label: str) -> tuple[Nlp, SolveOutcome]:
        """The run as one solve of the ride, for the planner's result.

        The NLP's ``unpack`` gives the applied trajectory (its size is the window's, what
        was solved). Converged when every window converged (RTI: never, one iteration is not a
        converged solve; :attr:`feasible` says whether every step was feasible).
        """
        traj = (self.q, self.qd, self.qdd)
        model_weights = self.weights
        nlp = dataclasses.replace(
            self.nlp, unpack=lambda _x: (traj, *model_weights), label=label, p_value=None
        )
        outcome = SolveOutcome(
            x=np.zeros(0),
            success=bool(np.all(self.converged) and self.feasible),
            status=", ".join(sorted(self.statuses)),
            iterations=int(np.sum(self.iterations)),
            solve_time_s=float(np.sum(self.step_times_s)),
            setup_time_s=self.setup_time_s,
            objective=self.objective,
            infeasibility=float(np.max(self.infeasibility)),
            history=list(self.history),
        )
        return nlp, outcome

    def step_time_stats(self) -> dict[str, float]:
        """p50, p99 and max of the time per window, s."""
        t = self.step_times_s
        return {
            "p50_s": float(np.percentile(t, 50.0)),
            "p99_s": float(np.percentile(t, 99.0)),
            "max_s": float(np.max(t)),
        }


@contextlib.contextmanager
def _collection_paused(paused: bool) -> Iterator[None]:
    """Python's cyclic garbage collector off inside the block (when ``paused``)."""
    was = gc.isenabled()
    if paused:
        gc.disable()
    try:
        yield
    finally:
        if paused and was:
            gc.enable()


def _solve(nlp: Nlp, x0: NDArray[np.float64], model: WindowModel, *, warm: bool) -> SolveOutcome:
    """One window solved to the tolerance; warm: from a shifted solution."""
    return solve_nlp(
        nlp,
        "riccati",
        x0,
        max_iterations=model.max_iterations,
        tolerance=model.tolerance,
        warm=warm,
        objective_scale=model.objective_scale,
        optimality_gap=model.optimality_gap,
        inertia_scaling=model.inertia_scaling,
    )


class _Solver:
    """How each window is solved: converged, or by the real-time iteration (RTI).

    RTI: the first window (from rest) and the last (the rest of the ride, applied whole)
    are solved to the tolerance; every other window is one step of
    :class:`~rms_planner.ocp.solvers.riccati.rti.RealTimeIteration` from the shifted
    primal-dual point. A step that stays infeasible after its halvings is finished by the
    converged solve from the shifted point (counted in :attr:`fallbacks`), and the
    iteration starts again from that solution.
    """

    def __init__(self, model: WindowModel, mode: str, *, warm: bool) -> None:
        self.model, self.rti_mode, self.warm = model, mode == "rti", warm
        self.rti: dict[int, RealTimeIteration] = {}
        self.fallbacks = 0
        self.backtracks = 0
        self.zero_steps = 0

    def _iteration(self, nlp: Nlp) -> RealTimeIteration:
        it = self.rti.get(nlp.n_samples)
        if it is None:
            m = self.model
            it = RealTimeIteration(
                stage_structure(nlp),
                mu=m.rti_mu,
                objective_scale=m.rti_objective_scale,
                tolerance=FEASIBILITY_TOLERANCE,
                backoff=m.rti_backoff,
            )
            self.rti[nlp.n_samples] = it
        return it

    def solve(
        self, nlp: Nlp, x0: NDArray[np.float64], *, shift: int | None, last: bool
    ) -> tuple[SolveOutcome, int]:
        """The window's solution from ``x0`` (``shift``: the stages moved, None at the start).

        Returns:
            (outcome, iterations): the iterations include a fallback's.
        """
        warm = self.warm and shift is not None
        if not self.rti_mode or last:
            out = _solve(nlp, x0, self.model, warm=warm)
            return out, out.iterations
        it = self._iteration(nlp)
        if shift is None or not it.initialised:
            out = _solve(nlp, x0, self.model, warm=warm)
            it.initialise(nlp, out.x)
            return out, out.iterations
        t0 = time.perf_counter()
        it.shift(nlp, x0, shift)
        try:
            step = it.step(nlp)
        except SolverError:
            step = None
        if step is not None and step.feasible:
            self.backtracks += step.backtracks
            self.zero_steps += int(step.alpha == 0.0)
            out = SolveOutcome(
                x=step.x,
                success=False,
                status="RTI_Step",
                iterations=1,
                solve_time_s=time.perf_counter() - t0,
                setup_time_s=0.0,
                objective=step.objective,
                infeasibility=step.infeasibility,
            )
            return out, 1
        self.fallbacks += 1
        out = _solve(nlp, x0, self.model, warm=self.warm)
        it.initialise(nlp, out.x)
        return out, out.iterations + 1


def run_receding(
    prep: PreparedReference,
    q_start: NDArray[np.float64],
    model: WindowModel,
    settings: RecedingSettings,
    *,
    perceived_reference: NDArray[np.float64] | None = None,
    progress: Callable[[ProgressInfo], None] | None = None,
) -> RecedingRun:
    """Plan a ride window by window from rest at ``q_start`` (module docstring).

    Args:
        prep: the prepared reference of the whole ride.
        q_start: (7,) the start pose (the ride starts at rest).
        model: what every window shares.
        settings: window, step, preview, mode (checked first).
        perceived_reference: (N, 6) the reference through the vestibular model, for the
            vestibular cost (``model.filter_dynamics`` given), else None.
        progress: called once per window (``iteration``: the window's index).

    Returns:
        The applied trajectory and the windows' account.

    Raises:
        OptionsError: a setting is invalid (:meth:`RecedingSettings.check`), before
            anything is solved.
        SolverError: a window could not be solved.
    """
    settings.check(model.limits)
    t_start = time.perf_counter()
    n, dt = prep.n_samples, float(prep.dt_s)
    w, m = samples(settings.window_s, dt) + 1, samples(settings.step_s, dt)
    windows = Windows(prep, perceived_reference, model, settings.preview)
    lay = windows.layout
    nx, nz = lay.nx, lay.nz
    q0 = np.asarray(q_start, dtype=np.float64)
    traj = np.zeros((3, n, q0.size))
    traj[0, 0] = q0
    vestibular = model.filter_dynamics is not None
    filt = Filter(model.library, model.filter_dynamics, q0) if vestibular else None  # type: ignore[arg-type]
    times, iters, infeas, rest, conv, statuses = [], [], [], [], [], set()
    start, z_prev, nlp = 0, None, None
    solver = _Solver(model, settings.mode, warm=m <= WARM_STEP_SHARE * (w - 1))
    history: list[ProgressInfo] = []
    # numpy's BLAS on one thread once for the loop (not per solve); RTI: no cyclic garbage
    # collection between the control steps (its pauses are the longest steps)
    with threadpool_limits(limits=1, user_api="blas"), _collection_paused(solver.rti_mode):
        while True:
            t0 = time.perf_counter()
            length = min(w, n - start)
            last = start + w >= n
            state: State = (traj[0, start], traj[1, start], traj[2, start])
            offset = None if filt is None else filt.v - filt.rest_state(state[0])
            data = windows.data(start, length, state, offset)
            nlp = windows.nlp(data)
            if z_prev is None:
                z0 = np.zeros((length, nz))
                z0[:, lay.q] = q0
                x0 = nlp.pack((z0[:, lay.q], z0[:, lay.qd], z0[:, lay.qd]), model.alpha, model.beta)
            else:
                z0 = shifted(z_prev, m, length, nx)
                z0[0, lay.q], z0[0, lay.qd], z0[0, lay.a] = state
                if filt is not None:
                    z0[0, lay.v] = filt.v
                x0 = flat(z0, nx)
            outcome, n_iter = solver.solve(nlp, x0, shift=None if z_prev is None else m, last=last)
            z = stages(outcome.x, length, nx, nz)
            commit = length - 1 if last else m
            q_c, qd_c, a_c = integrate(state, z[:commit, lay.u], dt)
            traj[:, start + 1 : start + 1 + commit] = np.stack([q_c, qd_c, a_c])
            if filt is not None:
                z_applied = z[:commit].copy()
                z_applied[:, lay.q] = np.vstack([state[0], q_c[:-1]])
                z_applied[:, lay.qd] = np.vstack([state[1], qd_c[:-1]])
                z_applied[:, lay.a] = np.vstack([state[2], a_c[:-1]])
                filt.advance(z_applied)
            times.append(time.perf_counter() - t0)
            iters.append(n_iter)
            infeas.append(outcome.infeasibility)
            rest.append(float(np.max(np.abs(z[-1, np.r_[lay.qd, lay.a]]))))
            conv.append(outcome.success)
            statuses.add(outcome.status.partition(": ")[0])  # the solver's word, not the tests
            info = ProgressInfo(
                len(times) - 1, float(outcome.objective), float(outcome.infeasibility), times[-1]
            )
            history.append(info)
            if progress is not None:
                progress(info)
            if last:
                break
            z_prev, start = z, start + m
    assert nlp is not None
    objective = _objective(prep, perceived_reference, model, traj)
    return RecedingRun(
        q=traj[0],
        qd=traj[1],
        qdd=traj[2],
        step_times_s=np.asarray(times),
        iterations=np.asarray(iters, dtype=int),
        infeasibility=np.asarray(infeas),
        end_rest=np.asarray(rest),
        converged=np.asarray(conv, dtype=bool),
        fallbacks=solver.fallbacks,
        zero_steps=solver.zero_steps,
        backtracks=solver.backtracks,
        statuses=statuses,
        nlp=nlp,
        window_samples=w,
        step_samples=m,
        weights=(model.alpha, model.beta),
        setup_time_s=time.perf_counter() - t_start - float(np.sum(times)),
        history=history,
        objective=objective,
    )


def _objective(
    prep: PreparedReference,
    perceived: NDArray[np.float64] | None,
    model: WindowModel,
    traj: NDArray[np.float64],
) -> float:
    """The full-horizon objective (sum of the stage costs) at the applied trajectory."""
    lay = model.library.layout
    n = prep.n_samples
    z = np.zeros((lay.nz, n))
    z[lay.q], z[lay.qd], z[lay.a] = traj[0].T, traj[1].T, traj[2].T
    z[lay.u, : n - 1] = np.diff(traj[2], axis=0).T / prep.dt_s
    if model.filter_dynamics is not None:  # the vestibular states along the ride
        filt = Filter(model.library, model.filter_dynamics, traj[0, 0])
        z[lay.v, : n - 1] = filt.advance(z[:, : n - 1].T).T
        z[lay.v, n - 1] = filt.v
    data = ProblemData(prep, model.alpha, model.beta, model.gamma, traj[0, 0], perceived)
    return float(np.sum(np.asarray(model.library.cost.map(n)(z, stage_data(data)))))


def window_model(
    options: PlannerOptions, library: StageLibrary, limits: JointLimits, perception: PerceptionSet
) -> WindowModel:
    """The windows' shared part for planner options (weights, solver settings).

    Args:
        options: the planner options (``cost``, ``rate_bound``, weights, solver settings).
        library: the stage functions of their layout.
        limits: the joint limits.
        perception: the vestibular parameter set (its model for the vestibular cost, its
            thresholds for the per-axis rate bound).
    """
    fd = None
    if options.cost == "vestibular":
        discrete = discretise(perception, KUKA_PERIOD_S)
        fd = FilterDynamics.from_model(discrete.a, discrete.b)
    return WindowModel(
        library=library,
        limits=limits,
        filter_dynamics=fd,
        alpha=options.alpha,
        beta=options.beta,
        gamma=options.gamma,
        rate_bounds=perception.thresholds[3:] if options.rate_bound == "perception" else None,
        tolerance=options.tolerance,
        max_iterations=options.max_iterations,
        objective_scale=options.objective_scale,
        optimality_gap=options.optimality_gap,
        inertia_scaling=options.inertia_scaling,
    )


__all__ = [
    "FEASIBILITY_TOLERANCE",
    "RecedingRun",
    "RecedingSettings",
    "State",
    "WindowModel",
    "run_receding",
    "window_model",
]
