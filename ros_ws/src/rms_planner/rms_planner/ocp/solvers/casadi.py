"""The CasADi NLP solvers IPOPT and FATROP (``nlpsol``) on an :class:`~rms_planner.ocp.problem.Nlp`.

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
(``python -m rms_planner.apps.bench``, overtaking 10 m/s):

* CasADi's bundled OpenBLAS (used by MUMPS) is set to one thread
  (:func:`single_threaded_blas`) unless ``OPENBLAS_NUM_THREADS`` is set. Its second
  thread only spun: full IPOPT solve 3.5 s either way, but 4.4 s user + 3.8 s system CPU
  time with two threads against 3.7 s + 0.05 s with one, so planning no longer takes the
  core a playback running beside it needs.
* MUMPS's workspace over-allocation ``mumps_mem_percent`` is 5 % instead of IPOPT's
  1000 %: less memory to fault in per factorisation, solve 4.0 s -> 3.5 s (full) and
  6.8 s -> 6.1 s (k = 21). IPOPT enlarges the workspace by itself if MUMPS asks.

A solver is created by :func:`create` (once per NLP structure: the cache is
:mod:`rms_planner.ocp.solve`'s) and run by :func:`run`. The outcome is never assumed:
success is ``stats()['success']``, and the last iterate is returned either way, marked
as failed when the solver did not converge.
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
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeAlias

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.outcome import (
    WARM_START_IPOPT,
    ProgressInfo,
    SolveOutcome,
    UnmetTest,
    failing,
    infeasibility,
    with_unmet,
)
from rms_planner.ocp.problem import Nlp


class IterationCallback(ca.Callback):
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
        """CasADi: inputs (the outputs of an nlpsol)."""
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        """CasADi: one output, the continue flag."""
        return 1

    def get_name_in(self, i: int) -> str:
        """CasADi: the name of input i."""
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        """CasADi: the name of the output."""
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        """CasADi: the shape of input i (dense x, g and multipliers, scalar f)."""
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self._nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self._ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[ca.DM]) -> list[int]:
        """CasADi: one iteration: report it; 0 lets the solver go on."""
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


Option: TypeAlias = bool | int | float | str | ca.Function | list[bool] | dict[str, "Option"]
"""A value of CasADi's solver options (nested for the plugin's own options)."""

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


WARM_START_FATROP: dict[str, float] = {"mu_init": 1e-4}
"""FATROP's initial barrier parameter for a start near the solution."""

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


def create(
    nlp: Nlp,
    solver: str,
    *,
    max_iterations: int,
    tolerance: float,
    max_time_s: float | None,
    warm: bool,
    verbose: bool,
    objective_scale: float = 1.0,
    mu_init: float | None = None,
) -> tuple[ca.Function, IterationCallback | None]:
    """Create the CasADi ``nlpsol`` of ``solver`` for the structure of ``nlp``.

    Args:
        nlp: the problem (its structure: the solver is reused for its data).
        solver: ``"ipopt"`` or ``"fatrop"``.
        max_iterations: iteration limit.
        tolerance: convergence tolerance.
        max_time_s: IPOPT's wall-time limit, or None.
        warm: start with a small barrier parameter (:data:`WARM_START_IPOPT`,
            :data:`WARM_START_FATROP`).
        verbose: FATROP prints its iteration log (parsed for live progress by :func:`run`).
        objective_scale: IPOPT's ``obj_scaling_factor`` (FATROP has none).
        mu_init: IPOPT's ``mu_init`` instead of the (warm) default (the certificate's
            warm restart: the last ``mu`` in the new units), or None.

    Returns:
        The solver function and, for IPOPT, its iteration callback.

    Raises:
        SolverError: unknown solver, an option it does not have, or CasADi refused it.
    """
    problem = {"x": nlp.x, "p": nlp.p, "f": nlp.f, "g": nlp.g}
    opts: dict[str, Option] = {"print_time": False}
    callback = None
    if solver == "ipopt":
        callback = IterationCallback(nlp)
        ipopt: dict[str, Option] = {
            "print_level": 0,
            "sb": "yes",
            "max_iter": int(max_iterations),
            "tol": float(tolerance),
            "constr_viol_tol": float(tolerance),
            "mumps_mem_percent": MUMPS_MEM_PERCENT,
        }
        if warm:
            ipopt.update(WARM_START_IPOPT)
        if mu_init is not None:
            ipopt["mu_init"] = float(mu_init)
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


def run(
    s: ca.Function,
    callback: IterationCallback | None,
    nlp: Nlp,
    solver: str,
    x0: NDArray[np.float64],
    *,
    progress: Callable[[ProgressInfo], None] | None,
    live_fatrop: bool,
    setup_started: float,
    objective_scale: float = 1.0,
    multipliers: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    tolerance: float | None = None,
) -> SolveOutcome:
    """Run a solver of :func:`create` on the data of ``nlp`` from ``x0``.

    Args:
        s: the solver function.
        callback: its iteration callback (IPOPT), or None.
        nlp: the problem (bounds, parameter values).
        solver: ``"ipopt"`` or ``"fatrop"``.
        x0: initial guess (clipped into the variable bounds).
        progress: called per iteration (IPOPT: callback; FATROP: parsed from its log).
        live_fatrop: FATROP prints its log (``create(verbose=True)``): parse it.
        setup_started: ``time.perf_counter()`` when the setup began (the setup time ends
            when the solve starts).
        objective_scale: the solver's ``obj_scaling_factor`` (for the certificate).
        multipliers: ``(lam_x, lam_g)`` to start from (a warm restart), or None.
        tolerance: IPOPT's ``tol``: a solve that does not converge names the tests its
            last iterate fails in its status (:func:`ipopt_unmet`); None: the status alone.

    Returns:
        The outcome with the last iterate.

    Raises:
        SolverError: the NLP has no parameter values, or the solver failed to run.
    """
    history: list[ProgressInfo] = []

    def report(info: ProgressInfo) -> None:
        history.append(info)
        if progress is not None:
            progress(info)

    if nlp.p_value is None:
        msg = f"solver: {nlp.label} has no parameter values"
        raise SolverError(msg)
    p_value = nlp.p_value
    x_init = np.clip(np.asarray(x0, dtype=np.float64), nlp.lbx, nlp.ubx)
    setup_time = time.perf_counter() - setup_started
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
            bounds = {"lbx": nlp.lbx, "ubx": nlp.ubx, "lbg": nlp.lbg, "ubg": nlp.ubg}
            if multipliers is not None:
                bounds |= {"lam_x0": multipliers[0], "lam_g0": multipliers[1]}
            res = s(x0=x_init, p=p_value, **bounds)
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
    ipopt = solver == "ipopt"
    success = bool(stats.get("success", False))
    if ipopt and not success and tolerance is not None:
        status = with_unmet(status, ipopt_unmet(nlp, stats, (x, g), tolerance))
    return SolveOutcome(
        x=x,
        success=success,
        status=status,
        iterations=iterations,
        solve_time_s=solve_time,
        setup_time_s=setup_time,
        objective=f,
        infeasibility=infeas,
        history=history,
        evaluation_time_s=evaluation_time(stats),
        objective_evaluations=int(stats.get("n_call_nlp_f", 0)),
        barrier_share=barrier_share(nlp, stats, f * objective_scale) if ipopt else None,
        objective_scale=objective_scale,
        lam_x=np.asarray(res["lam_x"]).reshape(-1) if ipopt else None,
        lam_g=np.asarray(res["lam_g"]).reshape(-1) if ipopt else None,
    )


def ipopt_unmet(
    nlp: Nlp,
    stats: dict[str, Any],
    point: tuple[NDArray[np.float64], NDArray[np.float64]],
    tolerance: float,
) -> list[UnmetTest]:
    """Indicators of the convergence tests IPOPT's last iterate fails: name, value, bound.

    The dual infeasibility and the barrier parameter are IPOPT's own (its iteration
    record); the complementarity products themselves are not returned (CasADi gives the
    net multiplier ``z_u - z_l`` of a two-sided bound), and on the central path they are
    ``mu``, so ``mu`` above the tolerance stands for the complementarity test. The
    constraint violation is computed from the point.

    Args:
        nlp: the problem (its bounds).
        stats: the solver's statistics.
        point: ``(x, g)`` at the last iterate.
        tolerance: IPOPT's ``tol`` (and ``constr_viol_tol``).
    """
    x, g = point
    record = stats.get("iterations", {})
    tests = [("constraint violation", infeasibility(nlp, x, g), tolerance)]
    for key, name in (("inf_du", "dual infeasibility"), ("mu", "complementarity (mu)")):
        values = record.get(key, [])
        if len(values):
            tests.append((name, float(values[-1]), tolerance))
    return failing(tests)


def bound_count(nlp: Nlp) -> int:
    """The finite bounds IPOPT puts a barrier on: of the variables and inequality rows."""
    lbg, ubg = np.asarray(nlp.lbg, float), np.asarray(nlp.ubg, float)
    ineq = lbg != ubg
    return int(
        np.isfinite(nlp.lbx).sum()
        + np.isfinite(nlp.ubx).sum()
        + np.isfinite(lbg[ineq]).sum()
        + np.isfinite(ubg[ineq]).sum()
    )


def barrier_share(nlp: Nlp, stats: dict[str, Any], scaled_objective: float) -> float | None:
    """IPOPT's barrier share of the objective: bound count x final ``mu`` over ``|f|``.

    ``sum z_i s_i`` on the central path (``z_i s_i = mu``; IPOPT's multipliers come back
    as ``z_u - z_l``, so the products are not available): every finite bound of the
    variables and of the inequality rows counts. None without the iteration record.
    """
    mus = stats.get("iterations", {}).get("mu", [])
    if not len(mus):
        return None
    barrier = bound_count(nlp) * float(mus[-1])
    f = abs(scaled_objective)
    return barrier / f if f > 0.0 else (float("inf") if barrier > 0.0 else 0.0)


def evaluation_time(stats: dict[str, Any]) -> float:
    """Wall time a CasADi solver spent in its NLP functions (sum of ``t_wall_nlp_*``), s."""
    return float(sum(float(v) for k, v in stats.items() if k.startswith("t_wall_nlp_")))


__all__ = [
    "MUMPS_MEM_PERCENT",
    "WARM_START_FATROP",
    "IterationCallback",
    "barrier_share",
    "bound_count",
    "create",
    "evaluation_time",
    "ipopt_unmet",
    "run",
    "single_threaded_blas",
]
