"""Running the planner's solvers on an :class:`~rms_planner.ocp.problem.Nlp`.

* **riccati** (:mod:`rms_planner.ocp.ipm`): IPOPT's interior-point algorithm with the
  Newton step solved stage by stage (a Riccati recursion in C), on the same derivative
  functions IPOPT gets. Its stage structure (:class:`~rms_planner.ocp.stage_structure.
  StageStructure`, index maps and evaluation buffers) is built once per NLP structure
  and cached like the other solvers; numpy's BLAS is held to one thread during the
  solve (its small dense blocks ran 4x slower with a second, spinning thread).

* **IPOPT** gets the NLP's own derivative functions (``grad_f``, ``jac_g``, ``hess_lag``:
  the exact Hessian assembled from the compiled one-stage Hessians), MUMPS, and an
  ``iteration_callback`` that reports every iteration live (objective and the primal
  infeasibility recomputed from the iterate). ``max_time_s`` maps to ``max_wall_time``.
* **FATROP** differentiates the NLP itself (through the compiled stage functions and
  their ``jac_`` / ``jac_jac_`` derivatives) and exploits the stage structure
  (``structure_detection='auto'`` with the equality flags). The casadi interface of
  FATROP calls no iteration callback and has no time limit (``max_time_s`` is not
  enforced). Live progress is read from FATROP's own iteration log instead: when a
  progress callback is given, FATROP prints at ``print_level`` 5, stdout (Python's
  ``sys.stdout``, where CasADi forwards solver messages, and file descriptor 1) is
  redirected for the duration of the solve, and each iteration line (iteration,
  objective, inf_pr) is parsed and passed to the callback as it is printed; everything
  else written to stdout meanwhile (FATROP's banner and timing table, and any other
  thread's output) is dropped. Without a callback
  nothing is redirected and progress is reported once, after the solve.

Two machine settings, both measured on the 2-core benchmark machine
(``python -m rms_planner.bench``, overtaking 10 m/s):

* CasADi's bundled OpenBLAS (used by MUMPS) is set to one thread
  (:func:`single_threaded_blas`) unless ``OPENBLAS_NUM_THREADS`` is set. Its second
  thread only spun: full IPOPT solve 3.5 s either way, but 4.4 s user + 3.8 s system CPU
  time with two threads against 3.7 s + 0.05 s with one, so planning no longer takes the
  core a playback running beside it needs.
* MUMPS's workspace over-allocation ``mumps_mem_percent`` is 5 % instead of IPOPT's
  1000 %: less memory to fault in per factorisation, solve 4.0 s -> 3.5 s (full) and
  6.8 s -> 6.1 s (k = 21). IPOPT enlarges the workspace by itself if MUMPS asks.

The outcome is never assumed: success is ``stats()['success']``, and the last iterate
is returned either way, marked as failed when the solver did not converge.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import re
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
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
        status: the solver's return status text.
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


def infeasibility(nlp: Nlp, x: NDArray[np.float64], g: NDArray[np.float64]) -> float:
    """Max violation of the constraint and variable bounds at an iterate."""
    viol = [
        np.max(np.maximum(nlp.lbg - g, 0.0), initial=0.0),
        np.max(np.maximum(g - nlp.ubg, 0.0), initial=0.0),
        np.max(np.maximum(nlp.lbx - x, 0.0), initial=0.0),
        np.max(np.maximum(x - nlp.ubx, 0.0), initial=0.0),
    ]
    return float(max(viol))


class _IterationCallback(ca.Callback):  # type: ignore[misc]
    """IPOPT iteration callback forwarding (iteration, objective, infeasibility)."""

    def __init__(self, nlp: Nlp) -> None:
        ca.Callback.__init__(self)
        self._nlp = nlp
        self._report: Callable[[ProgressInfo], None] | None = None
        self._t0 = time.perf_counter()
        self._nx = nlp.n_variables
        self._ng = nlp.n_constraints
        self.iteration = 0
        self.construct("rms_iteration_callback", {"enable_fd": False})

    def reset(self, nlp: Nlp, report: Callable[[ProgressInfo], None], t0: float) -> None:
        """Start reporting a new solve (the bounds of ``nlp`` give the infeasibility)."""
        self._nlp = nlp
        self._report = report
        self._t0 = t0
        self.iteration = 0

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self._nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self._ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: list[ca.DM]) -> list[int]:
        x = np.asarray(arg[0]).reshape(-1)
        f = float(arg[1])
        g = np.asarray(arg[2]).reshape(-1)
        info = ProgressInfo(
            iteration=self.iteration,
            objective=f,
            infeasibility=infeasibility(self._nlp, x, g),
            elapsed_s=time.perf_counter() - self._t0,
        )
        self.iteration += 1
        if self._report is not None:
            self._report(info)
        return [0]


MUMPS_MEM_PERCENT = 5
"""IPOPT's ``mumps_mem_percent`` (module docstring)."""

_BLAS_LIBRARY = "libcasadi-tp-openblas.so.0"
_blas_configured = False


def single_threaded_blas() -> bool:
    """Set CasADi's bundled OpenBLAS to one thread (once), unless the user chose a count.

    Returns:
        True if the thread count was set here, False if ``OPENBLAS_NUM_THREADS`` is set
        or CasADi ships no OpenBLAS of its own (another build: nothing to change).
    """
    global _blas_configured  # noqa: PLW0603
    if _blas_configured or "OPENBLAS_NUM_THREADS" in os.environ:
        return _blas_configured
    path = os.path.join(os.path.dirname(ca.__file__), _BLAS_LIBRARY)
    if not os.path.isfile(path):
        return False
    try:
        ctypes.CDLL(path).openblas_set_num_threads(1)
    except (OSError, AttributeError):
        return False
    _blas_configured = True
    return True


WARM_START_IPOPT: dict[str, object] = {
    "mu_init": 1e-5,
    "bound_push": 1e-6,
    "bound_frac": 1e-6,
    "warm_start_init_point": "yes",
}
"""IPOPT options for a start near the solution: a small initial barrier parameter keeps
the interior point from being pushed far off a good guess (multipliers start at zero).
1e-5 rather than 1e-4: from a supplied optimum, 1e-4 needed more iterations than the cold
start (35 against 33 on the tests' lateral pulse)."""

WARM_START_FATROP: dict[str, object] = {"mu_init": 1e-4}
"""FATROP's initial barrier parameter for a start near the solution."""

_SOLVERS: dict[tuple[object, ...], tuple[ca.Function, ca.Function, _IterationCallback | None]] = {}
_MAX_CACHED_SOLVERS = 8
"""Solvers are reused for NLPs of the same structure (same N, flags, robot)."""


_FATROP_ITERATION = re.compile(r"^\s*(\d+)\s+([-+]?\d+\.\d+e[-+]\d+)\s+(\d+\.\d+e[-+]\d+)\s")
"""An iteration line of FATROP's log: iteration, objective, inf_pr, ..."""


class _LineSink(io.TextIOBase):
    """A text stream that hands every complete line to a function."""

    def __init__(self, on_line: Callable[[str], None]) -> None:
        super().__init__()
        self._on_line = on_line
        self._buffer = ""
        self._lock = threading.Lock()

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        with self._lock:
            self._buffer += text
            *lines, self._buffer = self._buffer.split("\n")
        for line in lines:
            self._on_line(line + "\n")
        return len(text)


@contextlib.contextmanager
def _stdout_lines(on_line: Callable[[str], None]) -> Iterator[None]:
    """Feed every line written to stdout during the block to ``on_line``.

    CasADi forwards its solvers' messages to Python's ``sys.stdout``; native code that
    writes to the C stream lands on file descriptor 1. Both are redirected: sys.stdout
    to a line sink, fd 1 into a pipe read by a thread.
    """
    sys.stdout.flush()
    saved_stream = sys.stdout
    sys.stdout = _LineSink(on_line)
    saved_fd = None
    reader = None
    try:
        libc = ctypes.CDLL(None)
        libc.fflush(None)
        saved_fd = os.dup(1)
        read_end, write_end = os.pipe()
        os.dup2(write_end, 1)
        os.close(write_end)

        def pump() -> None:
            with os.fdopen(read_end, "r", errors="replace") as stream:
                for line in stream:
                    on_line(line)

        reader = threading.Thread(target=pump, name="fatrop-progress", daemon=True)
        reader.start()
    except (OSError, ValueError, AttributeError):
        saved_fd = None  # no usable fd 1: the Python-level redirection still works
    try:
        yield
    finally:
        sys.stdout = saved_stream
        if saved_fd is not None:
            ctypes.CDLL(None).fflush(None)
            os.dup2(saved_fd, 1)
            os.close(saved_fd)
        if reader is not None:
            reader.join(timeout=5.0)


_STAGE_STRUCTURES: dict[int, tuple[ca.Function, object]] = {}


def clear_solver_cache() -> None:
    """Forget the cached solver objects."""
    _SOLVERS.clear()
    _STAGE_STRUCTURES.clear()


def _create(
    nlp: Nlp,
    solver: str,
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None,
    warm: bool,
    verbose: bool,
    objective_scale: float = 1.0,
) -> tuple[ca.Function, _IterationCallback | None]:
    problem = {"x": nlp.x, "p": nlp.p, "f": nlp.f, "g": nlp.g}
    opts: dict[str, object] = {"print_time": False}
    callback = None
    if solver == "ipopt":
        callback = _IterationCallback(nlp)
        ipopt: dict[str, object] = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(max_iterations),
            "tol": float(tolerance),
            "constr_viol_tol": float(tolerance),
            "mumps_mem_percent": MUMPS_MEM_PERCENT,
        }
        if warm:
            ipopt.update(WARM_START_IPOPT)
        if not nlp.stage_structure:
            # The spline coefficients couple many rows of the KKT matrix; MUMPS's
            # automatic ordering fills in badly there: 0.91 s per iteration at N = 1001,
            # k = 21, against 0.14 s with AMD (QAMD 0.25, SCOTCH 0.20, METIS 0.22).
            ipopt["mumps_pivot_order"] = 0
        if max_time_s is not None:
            ipopt["max_wall_time"] = float(max_time_s)
        if objective_scale != 1.0:
            ipopt["obj_scaling_factor"] = float(objective_scale)
        opts.update(
            {
                "grad_f": nlp.grad_f,
                "jac_g": nlp.jac_g,
                "hess_lag": nlp.hess_lag,
                "no_nlp_grad": True,
                "calc_lam_p": False,
                "iteration_callback": callback,
                "ipopt": ipopt,
            }
        )
    elif solver == "fatrop":
        if objective_scale != 1.0:
            msg = "solver: fatrop (through CasADi) has no objective scaling"
            raise SolverError(msg)
        if not nlp.stage_structure:
            msg = f"solver: fatrop needs a stage-structured problem, {nlp.label} is not"
            raise SolverError(msg)
        opts.update(
            {
                "structure_detection": "auto",
                "equality": nlp.equality,
                "fatrop": {
                    "print_level": 5 if verbose else 0,
                    "max_iter": int(max_iterations),
                    "tol": float(tolerance),
                    **(WARM_START_FATROP if warm else {}),
                },
            }
        )
    else:
        msg = f"solver: unknown solver {solver!r}"
        raise SolverError(msg)
    try:
        return ca.nlpsol("rms_" + solver, solver, problem, opts), callback
    except RuntimeError as exc:
        msg = f"solver: could not create {solver} for {nlp.label}: {exc}"
        raise SolverError(msg) from exc


def solve_nlp(
    nlp: Nlp,
    solver: str,
    x0: NDArray[np.float64],
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None = None,
    progress: Callable[[ProgressInfo], None] | None = None,
    warm: bool = False,
    objective_scale: float = 1.0,
) -> SolveOutcome:
    """Solve the NLP from ``x0`` with the stage-structured interior point, IPOPT or FATROP.

    Args:
        nlp: the problem.
        solver: ``"riccati"``, ``"ipopt"`` or ``"fatrop"``.
        x0: initial guess (clipped into the variable bounds).
        max_iterations: iteration limit.
        tolerance: convergence tolerance.
        max_time_s: wall-time limit (riccati, IPOPT), or None.
        progress: called per iteration (riccati, IPOPT: callback; FATROP: parsed from
            its log).
        warm: ``x0`` is a good guess (a supplied, online or coarser solution): start
            with a small barrier parameter.
        objective_scale: factor on the objective inside the solver (not FATROP).

    Returns:
        The outcome with the last iterate.

    Raises:
        SolverError: unknown solver, or the solver could not be created or run.
    """
    history: list[ProgressInfo] = []

    def report(info: ProgressInfo) -> None:
        history.append(info)
        if progress is not None:
            progress(info)

    if solver == "riccati":
        return _solve_riccati(
            nlp,
            x0,
            max_iterations=max_iterations,
            tolerance=tolerance,
            max_time_s=max_time_s,
            progress=progress,
            warm=warm,
            objective_scale=objective_scale,
        )
    t0 = time.perf_counter()
    single_threaded_blas()
    live_fatrop = solver == "fatrop" and progress is not None
    key = (
        id(nlp.hess_lag),
        solver,
        int(max_iterations),
        float(tolerance),
        max_time_s,
        warm,
        live_fatrop,
        float(objective_scale),
    )
    cached = _SOLVERS.get(key)
    if cached is not None and cached[0] is nlp.hess_lag:
        _, s, callback = cached
    else:
        s, callback = _create(
            nlp,
            solver,
            max_iterations=max_iterations,
            tolerance=tolerance,
            max_time_s=max_time_s,
            warm=warm,
            verbose=live_fatrop,
            objective_scale=objective_scale,
        )
        _SOLVERS[key] = (nlp.hess_lag, s, callback)
        while len(_SOLVERS) > _MAX_CACHED_SOLVERS:
            _SOLVERS.pop(next(iter(_SOLVERS)))
    x_init = np.clip(np.asarray(x0, dtype=np.float64), nlp.lbx, nlp.ubx)
    setup_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    if callback is not None:
        callback.reset(nlp, report, t0)
    parsed = 0

    def on_line(line: str) -> None:
        nonlocal parsed
        m = _FATROP_ITERATION.match(line)
        if m:
            parsed += 1
            report(
                ProgressInfo(
                    iteration=int(m.group(1)),
                    objective=float(m.group(2)),
                    infeasibility=float(m.group(3)),
                    elapsed_s=time.perf_counter() - t0,
                )
            )

    capture = _stdout_lines(on_line) if live_fatrop else contextlib.nullcontext()
    try:
        with capture:
            res = s(x0=x_init, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg, p=nlp.p_value)
    except RuntimeError as exc:
        msg = f"solver: {solver} failed to run on {nlp.label}: {exc}"
        raise SolverError(msg) from exc
    solve_time = time.perf_counter() - t0
    stats = s.stats()
    x = np.asarray(res["x"]).reshape(-1)
    g = np.asarray(res["g"]).reshape(-1)
    f = float(res["f"])
    infeas = infeasibility(nlp, x, g)
    iterations = int(stats.get("iter_count", len(history)))
    raw = stats.get("return_status", "unknown")
    status = str(raw) if solver == "ipopt" else f"{stats.get('unified_return_status', raw)} ({raw})"
    if solver == "fatrop" and parsed == 0:
        report(ProgressInfo(iterations, f, infeas, solve_time))
    return SolveOutcome(
        x=x,
        success=bool(stats.get("success", False)),
        status=status,
        iterations=iterations,
        solve_time_s=solve_time,
        setup_time_s=setup_time,
        objective=f,
        infeasibility=infeas,
        history=history,
        evaluation_time_s=evaluation_time(stats),
        objective_evaluations=int(stats.get("n_call_nlp_f", 0)),  # type: ignore[call-overload]
    )


def _solve_riccati(
    nlp: Nlp,
    x0: NDArray[np.float64],
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None,
    progress: Callable[[ProgressInfo], None] | None,
    warm: bool,
    objective_scale: float,
) -> SolveOutcome:
    """The ``riccati`` solver (module docstring); same arguments as :func:`solve_nlp`."""
    from threadpoolctl import threadpool_limits  # noqa: PLC0415

    from rms_planner.ocp import riccati_c  # noqa: PLC0415
    from rms_planner.ocp.ipm import IpmSettings, solve_ipm  # noqa: PLC0415
    from rms_planner.ocp.stage_structure import StageStructure  # noqa: PLC0415

    t0 = time.perf_counter()
    if nlp.stage_sizes is None or not nlp.stage_structure:
        msg = (
            "solver: 'riccati' needs the stage structure of the full discretisation; "
            f"{nlp.label} has none"
        )
        raise SolverError(msg)
    hit = _STAGE_STRUCTURES.get(id(nlp.hess_lag))
    if hit is not None and hit[0] is nlp.hess_lag:
        structure = hit[1]
    else:
        riccati_c.library()  # compiled (or loaded from the cache) before the solve
        structure = StageStructure(nlp, *nlp.stage_sizes)
        _STAGE_STRUCTURES[id(nlp.hess_lag)] = (nlp.hess_lag, structure)
        while len(_STAGE_STRUCTURES) > _MAX_CACHED_SOLVERS:
            _STAGE_STRUCTURES.pop(next(iter(_STAGE_STRUCTURES)))
    assert isinstance(structure, StageStructure)
    settings = IpmSettings(
        tol=float(tolerance),
        max_iterations=int(max_iterations),
        max_time_s=max_time_s,
        mu_init=float(WARM_START_IPOPT["mu_init"]) if warm else 0.1,  # type: ignore[arg-type]
        bound_push=float(WARM_START_IPOPT["bound_push"]) if warm else 1e-2,  # type: ignore[arg-type]
        objective_scale=float(objective_scale),
    )
    setup = time.perf_counter() - t0
    with threadpool_limits(limits=1, user_api="blas"):
        return solve_ipm(nlp, structure, x0, settings, progress=progress, setup_time_s=setup)


def evaluation_time(stats: dict[str, object]) -> float:
    """Wall time a CasADi solver spent in its NLP functions (sum of ``t_wall_nlp_*``), s."""
    return float(
        sum(float(v) for k, v in stats.items() if k.startswith("t_wall_nlp_"))  # type: ignore[arg-type]
    )


__all__ = [
    "ProgressInfo",
    "SolveOutcome",
    "clear_solver_cache",
    "evaluation_time",
    "infeasibility",
    "single_threaded_blas",
    "solve_nlp",
]
