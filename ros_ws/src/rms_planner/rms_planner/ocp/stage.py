"""Symbolic per-sample pieces of the OCP and their compiled derivatives.

The cost formula is the one of :mod:`rms_planner.cost` (thesis eq. 3.14-3.18), written
again here in CasADi symbols so the solver objective and the numpy evaluation share no
code path (only the smoothing constants).

Why a "stage library": the NLP has one identical stage per 12 ms sample (1000 for 12 s).
Letting CasADi differentiate the whole expanded NLP makes a graph of millions of nodes
(slow to build, and its exact Hessian alone took most of the solve time in the virtual
machine). Instead the stage functions and their exact first and second derivatives are
generated once for ONE stage (a few thousand nodes), compiled to C with gcc and cached on
disk by the hash of the generated source (``~/.cache/rms_planner`` or
``$RMS_CACHE_DIR``), and the NLP's objective, gradient, constraint Jacobian and Lagrangian
Hessian are assembled from ``map`` calls of these (see :mod:`rms_planner.ocp.full`). If no C
compiler is found the same functions run in CasADi's virtual machine (slower, identical
results).

Stage variables ``z = [q (7), qd (7), (alpha, beta if tuned), u (7)]``, the layout of one
stage of the full discretisation (state then control). Stage data
``r = [f_ref (3), w_ref (3), higher, first, gamma, dt, alpha, beta]``: the reference
sample, the T_higher flag (1/0), 1 for the first stage (which carries the tuning term of
eq. 5.3), the weights and the period; alpha, beta in ``r`` are used only when not tuned.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from rms_planner.cost import ANGULAR_VELOCITY_EPS_RAD_S, SPECIFIC_FORCE_EPS_M_S2
from rms_planner.errors import SolverError

N_JOINTS = 7
N_STAGE_DATA = 12
"""Length of the stage data vector r."""

COMPILER_FLAGS = ("-O1", "-fPIC", "-shared")
"""gcc flags for the stage library (-O1: ~3x faster code than -O0 for ~4x compile time)."""


def _unit(v: ca.SX, eps: float) -> ca.SX:
    return v / ca.sqrt(ca.dot(v, v) + eps * eps)


def stage_cost_expression(
    head_motion: ca.Function,
    q: ca.SX,
    qd: ca.SX,
    qdd: ca.SX,
    r: ca.SX,
    *,
    alpha: ca.SX,
    beta: ca.SX,
    tuned: bool,
) -> ca.SX:
    """``dt * (a_abs^2 + a_dir^2 + w_dir^2 + higher * w_abs^2) + first * tuning``.

    Args:
        head_motion: ``head_motion(q, qd, qdd) -> (f_head, omega_head)`` (IMU convention).
        q: joint positions.
        qd: joint velocities.
        qdd: joint accelerations.
        r: stage data (see the module docstring).
        alpha: alpha (symbol when tuned, else ``r[10]``).
        beta: beta (symbol when tuned, else ``r[11]``).
        tuned: add the tuning term (eq. 5.3) on the first stage.

    Returns:
        The stage's contribution to the objective.
    """
    f_ref, w_ref = r[0:3], r[3:6]
    higher, first, gamma, dt = r[6], r[7], r[8], r[9]
    f_p, w_p = head_motion(q, qd, qdd)
    df = f_ref - f_p
    dw = w_ref - w_p
    a_abs2 = ca.dot(df, df) * (alpha * gamma) ** 2
    cos_f = ca.dot(_unit(f_ref, SPECIFIC_FORCE_EPS_M_S2), _unit(f_p, SPECIFIC_FORCE_EPS_M_S2))
    a_dir = (1 - cos_f) * gamma
    w_abs2 = ca.dot(dw, dw) * (beta * (1 - gamma)) ** 2
    cos_w = ca.dot(_unit(w_ref, ANGULAR_VELOCITY_EPS_RAD_S), _unit(w_p, ANGULAR_VELOCITY_EPS_RAD_S))
    w_dir = (1 - cos_w) * (1 - gamma)
    tuning = (1 / alpha - 1) + (1 / beta - 1) if tuned else 0
    return dt * (a_abs2 + a_dir**2 + w_dir**2 + higher * w_abs2) + first * tuning


@dataclass(frozen=True)
class StageLibrary:
    """Stage functions of one robot model (compiled when possible).

    All take column inputs; ``nz`` is the stage variable count (21, or 23 when tuned).

    Attributes:
        nz: stage variable count.
        tuned: alpha, beta are stage variables.
        cost: ``(z, r) -> ell`` the stage objective.
        cost_grad: ``(z, r) -> d ell / dz`` (nz).
        rate2: ``(z) -> |omega_P|^2`` for the T_lower constraint.
        rate2_grad: ``(z) -> d|omega_P|^2 / d[q, qd]`` (14).
        hess: ``(z, r, lam_f, lam_w) -> triu(lam_f d2 ell + lam_w d2 |omega|^2)`` dense
            upper triangle (nz x nz).
        compiled: True if the functions run as compiled C.
        path: the compiled shared library, or None.
    """

    nz: int
    tuned: bool
    cost: ca.Function
    cost_grad: ca.Function
    rate2: ca.Function
    rate2_grad: ca.Function
    hess: ca.Function
    compiled: bool
    path: str | None = None


def _symbolic_library(head_motion: ca.Function, tuned: bool) -> list[ca.Function]:
    nj = N_JOINTS
    q = ca.SX.sym("q", nj)
    qd = ca.SX.sym("qd", nj)
    u = ca.SX.sym("u", nj)
    r = ca.SX.sym("r", N_STAGE_DATA)
    if tuned:
        ab = ca.SX.sym("ab", 2)
        alpha, beta = ab[0], ab[1]
        z = ca.vertcat(q, qd, ab, u)
    else:
        alpha, beta = r[10], r[11]
        z = ca.vertcat(q, qd, u)
    ell = stage_cost_expression(head_motion, q, qd, u, r, alpha=alpha, beta=beta, tuned=tuned)
    _, w_p = head_motion(q, qd, ca.SX.zeros(nj))
    w2 = ca.dot(w_p, w_p)
    lam_f = ca.SX.sym("lam_f")
    lam_w = ca.SX.sym("lam_w")
    lag = lam_f * ell + lam_w * w2
    hess = ca.triu(ca.densify(ca.hessian(lag, z)[0]))
    qqd = ca.vertcat(q, qd)
    return [
        ca.Function(
            "rms_stage_cost", [z, r], [ell], ["z", "r"], ["ell"], {"is_diff_in": [True, False]}
        ),
        ca.Function(
            "rms_stage_cost_grad", [z, r], [ca.densify(ca.gradient(ell, z))], ["z", "r"], ["g"]
        ),
        ca.Function("rms_stage_rate2", [z], [w2], ["z"], ["w2"]),
        ca.Function("rms_stage_rate2_grad", [z], [ca.densify(ca.gradient(w2, qqd))], ["z"], ["g"]),
        ca.Function(
            "rms_stage_hess", [z, r, lam_f, lam_w], [hess], ["z", "r", "lam_f", "lam_w"], ["h"]
        ),
    ]


def cache_dir() -> Path:
    """Where compiled stage libraries are kept (``$RMS_CACHE_DIR`` or ~/.cache/rms_planner)."""
    env = os.environ.get("RMS_CACHE_DIR")
    base = Path(env) if env else Path.home() / ".cache" / "rms_planner"
    return base


def _compile(functions: list[ca.Function]) -> Path | None:
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        return None
    with tempfile.TemporaryDirectory(prefix="rms_stage_") as tmp:
        cg = ca.CodeGenerator("rms_stage.c", {"with_header": False})
        for f in functions:
            cg.add(f)
        cg.generate(tmp + os.sep)
        source = Path(tmp) / "rms_stage.c"
        digest = hashlib.sha256(source.read_bytes() + " ".join(COMPILER_FLAGS).encode())
        folder = cache_dir()
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / f"rms_stage_{digest.hexdigest()[:20]}.so"
        if target.is_file():
            return target
        # Compile next to the target and rename: os.replace is atomic on one filesystem,
        # so a concurrent process never loads a half-written library.
        partial = folder / f".{target.name}.{os.getpid()}.partial"
        proc = subprocess.run(  # noqa: S603
            [compiler, *COMPILER_FLAGS, str(source), "-o", str(partial), "-lm"],
            capture_output=True,
            text=True,
            check=False,
        )
        if proc.returncode != 0:
            partial.unlink(missing_ok=True)
            msg = f"stage library: {compiler} failed: {proc.stderr[-2000:]}"
            raise SolverError(msg)
        os.replace(partial, target)
        return target


def stage_library(head_motion: ca.Function, *, tuned: bool, compile_c: bool = True) -> StageLibrary:
    """Build (and compile, cached) the stage functions of a head-motion model.

    Args:
        head_motion: ``head_motion(q, qd, qdd) -> (f_head, omega_head)`` (SX).
        tuned: alpha, beta are stage variables.
        compile_c: compile with gcc (cached); False runs the CasADi virtual machine.

    Returns:
        The stage library.

    Raises:
        SolverError: if the compiler is present but fails.
    """
    functions = _symbolic_library(head_motion, tuned)
    compiled = False
    path = None
    if compile_c:
        # jac_<name> and jac_jac_<name> in the same library give the externals of the
        # cost and the rate first and second derivatives (CasADi's naming convention),
        # so solvers that differentiate the NLP themselves (FATROP) can use them too.
        derivatives = []
        for f in (functions[0], functions[2]):
            jac = f.jacobian()
            derivatives += [jac, jac.jacobian()]
        so = _compile(functions + derivatives)
        if so is not None:
            path = str(so)
            functions = [ca.external(f.name(), path) for f in functions]
            compiled = True
    cost, cost_grad, rate2, rate2_grad, hess = functions
    return StageLibrary(
        nz=2 * N_JOINTS + (2 if tuned else 0) + N_JOINTS,
        tuned=tuned,
        cost=cost,
        cost_grad=cost_grad,
        rate2=rate2,
        rate2_grad=rate2_grad,
        hess=hess,
        compiled=compiled,
        path=path,
    )


__all__ = [
    "COMPILER_FLAGS",
    "N_JOINTS",
    "N_STAGE_DATA",
    "StageLibrary",
    "cache_dir",
    "stage_cost_expression",
    "stage_library",
]
