"""The equality-constrained stage QP of one interior-point step, solved in O(N).

The QP (one Newton step of :mod:`rms_planner.ocp.solvers.riccati.ipm`)::

    min  sum_k z_k' H_k z_k / 2 + h_k' z_k
    s.t. x_k+1 = A_k x_k + B_k u_k + c_k      (gap k, multiplier lam_k+1)
         G_k z_k = d_k                       (local equalities, multiplier nu_k)

over stages ``z_k = [x_k, u_k]`` (k < n - 1) and the last stage ``x_n-1`` alone. Local
equalities exist only at the ends of the chain (the start pose and the start and end at
rest), and they are handled where the plain Riccati recursion cannot:

* the **last ``tail`` stages** form one dense KKT system, parametric in their first
  state ``xi = x_n-tail``: its value function ``V(xi) = xi'P xi / 2 + p'xi`` starts the
  recursion (the end-at-rest rows constrain more states than one stage's control can
  move, so they need several stages together);
* the **middle** is the Riccati recursion of :mod:`rms_planner.ocp.solvers.riccati.clib`;
* **stage 0** is a dense KKT system of its own with the value function of stage 1.

The Lagrangian convention is ``L = cost + sum lam_k+1'(A x + B u + c - x_k+1) +
sum nu'(G z - d)``, so ``lam_k = dV_k/dx_k``.

Convexity is checked on the way (the interior point's inertia test): every ``Q_uu`` of
the recursion must be positive definite and each dense block must have the inertia
(variables, constraints, 0); otherwise :class:`NotConvex` is raised and the caller
regularises the Hessian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from rms_planner.ocp.solvers.riccati import clib as riccati_c


class NotConvex(Exception):  # noqa: N818
    """The QP's Hessian is not positive definite on the constraints' null space."""


@dataclass
class StageQp:
    """One stage QP (arrays per stage; the last stage's control part is unused).

    Attributes:
        H: (n, nz, nz) symmetric Hessian blocks.
        h: (n, nz) linear terms.
        AB: (n - 1, nx, nz) the gaps' ``[A_k B_k]``; c: (n - 1, nx) their offsets.
        G: stage -> (m, nz) local equality rows (only the last stage's first nx
            columns are used there).
        d: stage -> (m,) their right-hand sides.
    """

    H: NDArray[np.float64]
    h: NDArray[np.float64]
    AB: NDArray[np.float64]
    c: NDArray[np.float64]
    G: dict[int, NDArray[np.float64]]
    d: dict[int, NDArray[np.float64]]

    @property
    def n(self) -> int:
        """Stages."""
        return int(self.H.shape[0])

    @property
    def nx(self) -> int:
        """States per stage."""
        return int(self.AB.shape[1])

    @property
    def nz(self) -> int:
        """Variables per stage (state and control)."""
        return int(self.H.shape[1])


@dataclass
class StageQpSolution:
    """The QP's solution.

    Attributes:
        z: (n, nz) primal step (the last stage's control part is 0).
        lam: (n - 1, nx) multipliers of the gaps (``lam[k]`` of gap k, ``lam_k+1``).
        nu: stage -> multipliers of its local equalities.
    """

    z: NDArray[np.float64]
    lam: NDArray[np.float64]
    nu: dict[int, NDArray[np.float64]]


_LWORK: dict[int, int] = {}


def _sytrf_lwork(n: int) -> int:
    """LAPACK's optimal workspace of ``dsytrf`` for order n (queried once per order)."""
    if n not in _LWORK:
        work, info = scipy.linalg.lapack.dsytrf_lwork(n, lower=1)
        _LWORK[n] = max(1, int(work)) if info == 0 else max(1, n)
    return _LWORK[n]


def _pivot_blocks(ipiv: NDArray[np.int32]) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """The 1x1 and the first rows of the 2x2 blocks of D from LAPACK's ``?sytrf`` pivots.

    With ``lower``, a negative ``ipiv[k] == ipiv[k + 1]`` marks the 2x2 block of rows k,
    k + 1; read in order, because two neighbouring blocks may share a pivot value.
    """
    ones: list[int] = []
    twos: list[int] = []
    k, n = 0, ipiv.size
    piv = ipiv.tolist()
    while k < n:
        if piv[k] > 0:
            ones.append(k)
            k += 1
        else:
            twos.append(k)
            k += 2
    return np.asarray(ones, dtype=np.int_), np.asarray(twos, dtype=np.int_)


def _inertia_ok(kkt: NDArray[np.float64], n_var: int) -> bool:
    """The symmetric KKT matrix has n_var positive and the rest negative eigenvalues.

    Sylvester's law of inertia on the Bunch-Kaufman factorisation ``L D L'`` (LAPACK's
    ``dsytrf``, without forming L as ``scipy.linalg.ldl`` does): D is block diagonal with
    1x1 and 2x2 blocks, whose signs are read directly.
    """
    lu, ipiv, info = scipy.linalg.lapack.dsytrf(kkt, lower=1, lwork=_sytrf_lwork(kkt.shape[0]))
    if info < 0:  # an argument LAPACK refused: a programming error, not an inertia
        msg = f"stage QP: dsytrf argument {-info} is invalid"
        raise ValueError(msg)
    if info > 0:  # D is exactly singular
        return False
    ones, twos = _pivot_blocks(ipiv)
    diag = np.diagonal(lu)
    d1 = diag[ones]
    a, b, c = diag[twos], diag[twos + 1], lu[twos + 1, twos]
    det = a * b - c * c
    if np.any(d1 == 0.0) or np.any(det == 0.0) or not np.all(np.isfinite(det)):
        return False
    if not np.all(np.isfinite(d1)):
        return False
    positive = int(np.sum(d1 > 0)) + int(np.sum(det < 0)) + 2 * int(np.sum((det > 0) & (a + b > 0)))
    negative = int(np.sum(d1 < 0)) + int(np.sum(det < 0)) + 2 * int(np.sum((det > 0) & (a + b < 0)))
    return positive == n_var and negative == kkt.shape[0] - n_var


def _dense_block(
    qp: StageQp, k0: int, *, parametric: bool
) -> tuple[NDArray[np.float64], NDArray[np.float64], int, list[int], dict[int, slice], int]:
    """The KKT matrix and right-hand side of stages k0 .. n - 1 (see the module docstring).

    Returns:
        (kkt, rhs, n_var, offsets, nu_rows, lam_row0): the matrix, the right-hand side
        for xi = 0 (the parameter's columns are the identity in the last nx rows when
        ``parametric``), the variable count, each stage's variable offset, each local
        equality's rows, and the first gap row.
    """
    n, nx, nz = qp.n, qp.nx, qp.nz
    nu = nz - nx
    sizes = [nz] * (n - 1 - k0) + [nx]
    offsets = list(np.concatenate([[0], np.cumsum(sizes)]).astype(int))
    n_var = int(offsets[-1])
    n_gap = nx * (n - 1 - k0)
    eq = {k: qp.G[k] for k in sorted(qp.G) if k >= k0 and qp.G[k].shape[0]}
    n_eq = sum(g.shape[0] for g in eq.values())
    n_con = n_gap + n_eq + (nx if parametric else 0)
    dim = n_var + n_con
    kkt = np.zeros((dim, dim))
    rhs = np.zeros(dim)
    for i, k in enumerate(range(k0, n)):
        o, s = offsets[i], sizes[i]
        kkt[o : o + s, o : o + s] = qp.H[k, :s, :s]
        rhs[o : o + s] = -qp.h[k, :s]
    row = n_var
    lam_row0 = row
    for i, k in enumerate(range(k0, n - 1)):
        o, o1 = offsets[i], offsets[i + 1]
        kkt[row : row + nx, o : o + nz] = qp.AB[k]
        kkt[row : row + nx, o1 : o1 + nx] = -np.eye(nx)
        rhs[row : row + nx] = -qp.c[k]
        row += nx
    nu_rows: dict[int, slice] = {}
    for k, g in eq.items():
        i = k - k0
        s = sizes[i]
        m = g.shape[0]
        kkt[row : row + m, offsets[i] : offsets[i] + s] = g[:, :s]
        rhs[row : row + m] = qp.d[k]
        nu_rows[k] = slice(row, row + m)
        row += m
    if parametric:
        kkt[row : row + nx, 0:nx] = np.eye(nx)
    kkt = np.tril(kkt) + np.tril(kkt, -1).T
    del nu
    return kkt, rhs, n_var, offsets, nu_rows, lam_row0


def tail_length(qp: StageQp) -> int:
    """Stages of the dense end block: enough controls for the end's equality rows."""
    nu = qp.nz - qp.nx
    m_end = sum(g.shape[0] for k, g in qp.G.items() if k > 0)
    return max(3, -(-m_end // max(nu, 1)) + 2)


def solve(qp: StageQp) -> StageQpSolution:
    """Solve the stage QP (see the module docstring).

    Raises:
        NotConvex: the Hessian needs regularising.
        ValueError: local equalities outside the first stage and the dense end block.
    """
    n, nx, nz = qp.n, qp.nx, qp.nz
    tail = tail_length(qp)
    inner = [k for k in qp.G if 0 < k < n - tail and qp.G[k].shape[0]]
    if inner:
        msg = f"stage QP: local equality rows at stages {inner[:5]} (only the ends are supported)"
        raise ValueError(msg)
    z = np.zeros((n, nz))
    lam = np.zeros((max(n - 1, 0), nx))
    nus: dict[int, NDArray[np.float64]] = {}
    if n <= tail + 1:  # short: one dense system
        kkt, rhs, n_var, offsets, nu_rows, row0 = _dense_block(qp, 0, parametric=False)
        if not _inertia_ok(kkt, n_var):
            raise NotConvex
        sol = np.asarray(np.linalg.solve(kkt, rhs), dtype=np.float64)
        for i in range(n):
            s = nz if i < n - 1 else nx
            z[i, :s] = sol[offsets[i] : offsets[i] + s]
        lam[:] = sol[row0 : row0 + nx * (n - 1)].reshape(n - 1, nx)
        nus = {k: sol[r] for k, r in nu_rows.items()}
        return StageQpSolution(z, lam, nus)

    # ---- the dense end block, parametric in xi = x_k0 --------------------------------
    k0 = n - tail
    kkt, rhs, n_var, offsets, nu_rows, row0 = _dense_block(qp, k0, parametric=True)
    if not _inertia_ok(kkt, n_var):
        raise NotConvex
    cols = np.zeros((kkt.shape[0], 1 + nx))
    cols[:, 0] = rhs
    cols[-nx:, 1:] = np.eye(nx)
    lu = scipy.linalg.lu_factor(kkt, check_finite=False)
    sens = scipy.linalg.lu_solve(lu, cols, check_finite=False)
    mu0, mu1 = sens[-nx:, 0], sens[-nx:, 1:]
    p_end = -mu0
    P_end = -0.5 * (mu1 + mu1.T)

    # ---- the Riccati recursion over stages 1 .. k0 - 1 -------------------------------
    mid = slice(1, k0)
    failed, P, p, K, kk = riccati_c.backward(
        np.ascontiguousarray(qp.H[mid]),
        np.ascontiguousarray(qp.h[mid]),
        np.ascontiguousarray(qp.AB[mid]),
        np.ascontiguousarray(qp.c[mid]),
        P_end=np.ascontiguousarray(P_end),
        p_end=np.ascontiguousarray(p_end),
    )
    if failed >= 0:
        raise NotConvex

    # ---- stage 0 with V_1 -------------------------------------------------------------
    ab = qp.AB[0]
    P1, p1 = P[0], p[0]
    q0 = qp.H[0] + ab.T @ P1 @ ab
    g0 = qp.h[0] + ab.T @ (P1 @ qp.c[0] + p1)
    G0 = qp.G.get(0, np.zeros((0, nz)))
    m0 = G0.shape[0]
    kkt0 = np.zeros((nz + m0, nz + m0))
    kkt0[:nz, :nz] = 0.5 * (q0 + q0.T)
    kkt0[nz:, :nz] = G0
    kkt0[:nz, nz:] = G0.T
    if not _inertia_ok(kkt0, nz):
        raise NotConvex
    sol0 = np.linalg.solve(kkt0, np.concatenate([-g0, qp.d.get(0, np.zeros(0))]))
    z[0] = sol0[:nz]
    if m0:
        nus[0] = sol0[nz:]
    x1 = ab @ z[0] + qp.c[0]

    # ---- rollout ------------------------------------------------------------------------
    xs, us, lams = riccati_c.forward(
        np.ascontiguousarray(qp.AB[mid]),
        np.ascontiguousarray(qp.c[mid]),
        P=P,
        p=p,
        K=K,
        kk=kk,
        x0=x1,
    )
    z[1:k0, :nx] = xs[:-1]
    z[1:k0, nx:] = us
    lam[0:k0] = lams  # lam_1 .. lam_k0: gaps 0 .. k0 - 1
    xi = xs[-1]
    blk = sens[:, 0] + sens[:, 1:] @ xi
    for i, k in enumerate(range(k0, n)):
        s = nz if k < n - 1 else nx
        z[k, :s] = blk[offsets[i] : offsets[i] + s]
    lam[k0:] = blk[row0 : row0 + nx * (n - 1 - k0)].reshape(n - 1 - k0, nx)
    nus.update({k: blk[r] for k, r in nu_rows.items()})
    return StageQpSolution(z, lam, nus)


def residual(qp: StageQp, sol: StageQpSolution) -> float:
    """Largest KKT residual of a solution (for tests and checks)."""
    n, nx = qp.n, qp.nx
    z, lam = sol.z, sol.lam
    grad = np.einsum("kij,kj->ki", qp.H, z) + qp.h
    grad[:, :nx] -= np.vstack([np.zeros((1, nx)), lam])
    if n > 1:
        grad[:-1] += np.einsum("kji,kj->ki", qp.AB, lam)
    for k, g in qp.G.items():
        if g.shape[0]:
            grad[k] += g.T @ sol.nu[k]
    grad[-1, nx:] = 0.0
    gaps = np.einsum("kij,kj->ki", qp.AB, z[:-1]) + qp.c - z[1:, :nx]
    eqs = [g @ z[k] - qp.d[k] for k, g in qp.G.items() if g.shape[0]]
    parts = [np.abs(grad).max(), np.abs(gaps).max(initial=0.0)]
    parts += [np.abs(e).max() for e in eqs]
    return float(max(parts))


__all__ = ["NotConvex", "StageQp", "StageQpSolution", "residual", "solve", "tail_length"]
