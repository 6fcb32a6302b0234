"""The stage structure of a full-discretisation NLP, read off its own derivative functions.

:mod:`rms_planner.ocp.solvers.riccati.ipm` solves exactly the NLP that IPOPT gets (the same
``grad_f``,
``jac_g``, ``hess_lag`` and bounds); this module finds its stage structure from the
sparsity patterns alone, once per NLP structure, and turns each evaluation into stage
blocks:

* variables: stage k < n - 1 is ``z_k = x[k nz : (k + 1) nz]``, the last stage holds only
  its ``nx`` states;
* a **gap row** touches two neighbouring stages and ``x_k+1`` in exactly one state
  entry, with coefficient 1 (``x_k+1,i - F_i(z_k) = 0``); every state of every stage
  k >= 1 has one;
* a **local row** touches one stage: an equality (start pose, start and end at rest,
  the vestibular model's initial state) or an inequality (the rate bound);
* the Lagrangian Hessian is block diagonal by stage.

Anything else (the B-spline's coefficients, which couple all stages) is refused with a
:class:`~rms_planner.errors.SolverError` naming what does not fit.

Evaluations go through CasADi's buffer interface (no copies of the sparse outputs); the
nonzeros are scattered into the stage blocks with index maps computed here.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.sparse
from numpy.typing import NDArray

from rms_planner.errors import SolverError
from rms_planner.ocp.problem import Nlp
from rms_planner.ocp.solvers.riccati import clib as riccati_c

_I32 = NDArray[np.int32]
_I64 = NDArray[np.int64]
_BlockMaps = tuple[_I32, _I32, _I32, _I64, _I64, _I64]
"""The Hessian's per-block scatter maps: (up, low, off) of a middle stage (int32, for the
C library), then of the last stage."""


class _Evaluator:
    """A CasADi function evaluated into preallocated numpy arrays (buffer interface)."""

    def __init__(self, f: ca.Function) -> None:
        self._buf, self._eval = f.buffer()
        self.out = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, o in enumerate(self.out):
            # casadi's stub lists the buffer size too; SWIG takes it from the memoryview
            self._buf.set_res(i, o.data)  # type: ignore[call-arg]
        self._args: list[NDArray[np.float64]] = []

    def __call__(self, *args: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        self._args = [np.ascontiguousarray(a, dtype=np.float64) for a in args]
        for i, a in enumerate(self._args):
            # the buffer size: as in set_res above
            self._buf.set_arg(i, a.data)  # type: ignore[call-arg]
        self._eval()
        return self.out


def _compact(a: _I64, bound: int) -> _I32 | _I64:
    """``a`` (values in ``[0, bound)``) as int32 when ``bound`` fits, else as it is."""
    return a.astype(np.int32) if bound < np.iinfo(np.int32).max else a


def _hessian_block_maps(hs: ca.Sparsity, n: int, nz: int) -> _BlockMaps | None:
    """The per-block Hessian maps when every stage but the last has stage 0's pattern.

    The pattern is compared with the block-diagonal one built from its first and last
    blocks inside CasADi (no triplets in Python); None when it differs (the general maps
    of :meth:`StageStructure._read_hessian` then apply, or refuse the NLP).
    """
    m0 = (n - 1) * nz
    first, _ = hs.sub(list(range(nz)), list(range(nz)), False)
    last_cols = list(range(m0, hs.size2()))
    last, _ = hs.sub(last_cols, last_cols, False)
    if not hs.is_equal(ca.diagcat(*([first] * (n - 1)), last)):
        return None
    i32 = np.int32
    br, bc = (np.asarray(v, dtype=i32) for v in first.get_triplet())
    lr, lc = (np.asarray(v, dtype=np.int64) for v in last.get_triplet())
    off_b, off_l = np.flatnonzero(br != bc), np.flatnonzero(lr != lc)
    return (
        br * nz + bc,
        (bc * nz + br)[off_b],
        off_b.astype(i32),
        lr * nz + lc,
        (lc * nz + lr)[off_l],
        off_l,
    )


@dataclass
class Blocks:
    """One evaluation of the NLP's derivatives as stage blocks.

    Attributes:
        f: objective.
        grad: (n, nz) objective gradient (last stage's control part 0).
        g: (ng,) constraint values.
        jac: the sparse Jacobian (CSC, for residuals).
        AB: (n - 1, nx, nz) ``[A_k B_k]``: minus the derivative of gap k's rows
            (state-ordered, ``x_k+1 - F(z_k)``) in ``z_k``, i.e. the Jacobian of F.
        g_eq: (m_eq, nz) local equality rows' derivatives in their stage.
        j_in: (m_in, nz) local inequality rows' derivatives in their stage.
    """

    f: float
    grad: NDArray[np.float64]
    g: NDArray[np.float64]
    jac: scipy.sparse.csc_matrix
    AB: NDArray[np.float64]
    g_eq: NDArray[np.float64]
    j_in: NDArray[np.float64]


class StageStructure:
    """Index maps of one NLP structure (see the module docstring).

    Attributes:
        n, nx, nz, nu: stages, states, stage variables, controls.
        gap_rows: (n - 1, nx) constraint row of gap k for state i.
        eq_rows, eq_stage: local equality rows and their stages.
        in_rows, in_stage: local inequality rows and their stages.
    """

    def __init__(self, nlp: Nlp, nx: int, nz: int) -> None:
        n = nlp.n_samples
        self.n, self.nx, self.nz, self.nu = n, nx, nz, nz - nx
        n_var = nlp.n_variables
        if n < 2 or n_var != (n - 1) * nz + nx:
            msg = (
                f"solver: 'riccati' needs stage-ordered variables ((N - 1) {nz} + {nx}); "
                f"{nlp.label} has {n_var} for N = {n}"
            )
            raise SolverError(msg)
        self.n_var, self.ng = n_var, nlp.n_constraints
        sp = nlp.jac_g.sparsity_out(1)
        self._jac_shape = (sp.size1(), sp.size2())
        self._jac_indices = np.array(sp.row(), dtype=np.int32)
        self._jac_indptr = np.array(sp.colind(), dtype=np.int32)
        self._read_jacobian(nlp)
        self._h_block: _BlockMaps | None = _hessian_block_maps(nlp.hess_lag.sparsity_out(0), n, nz)
        if self._h_block is None:  # the general (larger) maps only when needed
            self._read_hessian(nlp)
        self._grad_f = _Evaluator(nlp.grad_f)
        self._jac_g = _Evaluator(nlp.jac_g)
        self._hess = _Evaluator(nlp.hess_lag)
        self._fg = _Evaluator(ca.Function("rms_fg", [nlp.x, nlp.p], [nlp.f, nlp.g]))
        self._checked_gaps = False
        self._h_buffer: NDArray[np.float64] | None = None
        self._ab_buffer: NDArray[np.float64] | None = None

    def _read_jacobian(self, nlp: Nlp) -> None:
        """The row classes and the Jacobian's index maps, from its CSC pattern.

        The columns (so the stages) come in order: stage k's nonzeros are the contiguous
        range ``indptr[k nz] : indptr[(k + 1) nz]``, so the per-nonzero stage and column
        are two ``repeat``s (int32, as the row indices), no triplet.
        """
        n, nx, nz, ng, n_var = self.n, self.nx, self.nz, self.ng, self.n_var
        jr, indptr = self._jac_indices, self._jac_indptr
        bounds = indptr[np.minimum(np.arange(n + 1) * nz, n_var)]
        js = np.repeat(np.arange(n, dtype=np.int32), np.diff(bounds))  # stage of each nonzero
        col = np.repeat(np.arange(n_var, dtype=np.int32), np.diff(indptr))
        lo = np.full(ng, n, dtype=np.int32)  # int32 as js: ufunc.at is slow on mixed types
        hi = np.full(ng, -1, dtype=np.int32)
        np.minimum.at(lo, jr, js)
        np.maximum.at(hi, jr, js)
        empty = hi < 0
        equality = np.asarray(nlp.equality, dtype=bool)
        if np.any(empty & equality):
            msg = f"solver: 'riccati': {nlp.label} has equality rows without variables"
            raise SolverError(msg)
        span = hi - lo
        if np.any(span > 1):
            bad = int(np.flatnonzero(span > 1)[0])
            msg = (
                f"solver: 'riccati' needs constraints that couple neighbouring stages only; "
                f"row {bad} of {nlp.label} spans stages {lo[bad]}..{hi[bad]}"
            )
            raise SolverError(msg)
        gap = span == 1
        # gap rows: the one entry in stage k+1 names the state the row defines
        on_gap = gap[jr]
        nxt = on_gap & (js == hi[jr])
        self._next_nz = np.flatnonzero(nxt)  # their Jacobian entries must be 1
        r_next = jr[self._next_nz]
        s_next = col[self._next_nz] - js[self._next_nz] * nz  # the state of stage k+1
        per_row = np.bincount(r_next, minlength=ng)[gap]
        if np.any(s_next >= nx) or np.any(per_row != 1):
            msg = f"solver: 'riccati': the gap rows of {nlp.label} are not x_k+1 = F(z_k)"
            raise SolverError(msg)
        self.gap_rows = np.full((n - 1, nx), -1, dtype=np.int64)
        self.gap_rows[lo[r_next], s_next] = r_next
        # each gap row fills one entry: all filled and as many rows as entries = one each
        if np.any(self.gap_rows < 0) or r_next.size != self.gap_rows.size:
            msg = f"solver: 'riccati': not every state of {nlp.label} has one gap row"
            raise SolverError(msg)
        row_state = np.full(ng, -1, dtype=np.int64)
        row_state[self.gap_rows.reshape(-1)] = np.tile(np.arange(nx), n - 1)
        del r_next, s_next, per_row
        on_gap &= ~nxt
        d_src = np.flatnonzero(on_gap)
        del on_gap, nxt
        r = jr[d_src]
        d_dst = (lo[r].astype(np.int64) * nx + row_state[r]) * nz
        d_dst += col[d_src] - js[d_src] * nz
        del r, row_state
        # the per-iteration scatter maps as int32 where they fit (numpy indexes with
        # int32 in buffered chunks, no full-length intp copy)
        self._d_src = _compact(d_src, jr.size)
        self._d_dst = _compact(d_dst, (n - 1) * nx * nz)
        del d_src, d_dst
        local = (span == 0) & ~empty
        lo64 = lo.astype(np.int64)
        self.eq_rows = np.flatnonzero(local & equality)
        self.eq_stage = lo64[self.eq_rows]
        self.in_rows = np.flatnonzero(local & ~equality)
        self.in_stage = lo64[self.in_rows]
        pos = np.full(ng, -1, dtype=np.int64)
        pos[self.eq_rows] = np.arange(self.eq_rows.size)
        pos[self.in_rows] = np.arange(self.in_rows.size)
        kind = np.zeros(ng, dtype=np.int8)  # 1: local equality, 2: local inequality
        kind[self.eq_rows] = 1
        kind[self.in_rows] = 2
        kind_nz = kind[jr]
        self._eq_src = np.flatnonzero(kind_nz == 1)
        self._eq_dst = pos[jr[self._eq_src]] * nz + (col[self._eq_src] - js[self._eq_src] * nz)
        in_src = np.flatnonzero(kind_nz == 2)
        self._in_src = _compact(in_src, jr.size)
        self._in_dst = _compact(pos[jr[in_src]] * nz + (col[in_src] - js[in_src] * nz), ng * nz)

    def _read_hessian(self, nlp: Nlp) -> None:
        """The general Hessian maps (any block-diagonal pattern), from its triplets.

        Raises:
            SolverError: the Hessian couples stages.
        """
        n, nz = self.n, self.nz
        col_stage = np.minimum(np.arange(self.n_var) // nz, n - 1)
        col_local = np.arange(self.n_var) - col_stage * nz
        hs = nlp.hess_lag.sparsity_out(0)
        hr, hc = (np.asarray(v, dtype=np.int64) for v in hs.get_triplet())
        if np.any(col_stage[hr] != col_stage[hc]):
            msg = f"solver: 'riccati': the Hessian of {nlp.label} couples stages"
            raise SolverError(msg)
        flat = col_stage[hr] * nz * nz
        up = col_local[hr] * nz + col_local[hc]
        low = col_local[hc] * nz + col_local[hr]
        off = hr != hc
        self._h_up = flat + up
        self._h_off = np.flatnonzero(off)
        self._h_low = flat[off] + low[off]

    def stage_view(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """(n, nz) stage blocks of a variable vector (the last stage's control part 0)."""
        out = np.zeros(self.n * self.nz)
        out[: self.n_var] = x
        return out.reshape(self.n, self.nz)

    def flat(self, z: NDArray[np.float64]) -> NDArray[np.float64]:
        """The variable vector of (n, nz) stage blocks."""
        return np.ascontiguousarray(z).reshape(-1)[: self.n_var].copy()

    def objective_constraints(
        self, x: NDArray[np.float64], p: NDArray[np.float64], scale: float = 1.0
    ) -> tuple[float, NDArray[np.float64]]:
        """``scale f(x)`` and g(x)."""
        f, g = self._fg(x, p)
        return scale * float(f[0]), g.copy()

    def evaluate(
        self, x: NDArray[np.float64], p: NDArray[np.float64], scale: float = 1.0
    ) -> Blocks:
        """Objective (times ``scale``), constraints and first derivatives as stage blocks.

        ``AB`` of the result is a buffer that the next call overwrites.
        """
        f, grad = self._grad_f(x, p)
        g, jd = self._jac_g(x, p)
        if not self._checked_gaps:
            if not np.all(jd[self._next_nz] == 1.0):
                msg = "solver: 'riccati': the gap rows' coefficient of x_k+1 is not 1"
                raise SolverError(msg)
            self._checked_gaps = True
            self._next_nz = self._next_nz[:0]  # checked once per structure: not needed again
        n, nx, nz = self.n, self.nx, self.nz
        if self._ab_buffer is None:  # reused: the pattern is fixed, the rest stays 0
            self._ab_buffer = np.zeros((n - 1) * nx * nz)
        AB = self._ab_buffer
        d = jd[self._d_src]  # one temporary, negated in place
        AB[self._d_dst] = np.negative(d, out=d)
        g_eq = np.zeros(self.eq_rows.size * nz)
        g_eq[self._eq_dst] = jd[self._eq_src]
        j_in = np.zeros(self.in_rows.size * nz)
        j_in[self._in_dst] = jd[self._in_src]
        jac = scipy.sparse.csc_matrix(self._jac_shape)  # the structure is known: no checks
        jac.data, jac.indices, jac.indptr = jd.copy(), self._jac_indices, self._jac_indptr
        return Blocks(
            f=scale * float(f[0]),
            grad=self.stage_view(scale * grad),
            g=g.copy(),
            jac=jac,
            AB=AB.reshape(n - 1, nx, nz),
            g_eq=g_eq.reshape(-1, nz),
            j_in=j_in.reshape(-1, nz),
        )

    def identity_blocks(self) -> NDArray[np.float64]:
        """(n, nz, nz) identity blocks, in the buffer :meth:`hessian` returns next."""
        n, nz = self.n, self.nz
        if self._h_buffer is None:
            self._h_buffer = np.zeros((n, nz * nz))
        out = self._h_buffer.reshape(n, nz, nz)
        out[:] = 0.0
        out[:, np.arange(nz), np.arange(nz)] = 1.0
        return out

    def hessian(
        self,
        x: NDArray[np.float64],
        p: NDArray[np.float64],
        lam_g: NDArray[np.float64],
        scale: float = 1.0,
    ) -> NDArray[np.float64]:
        """(n, nz, nz) full stage blocks of the Lagrangian's Hessian (objective weight ``scale``).

        The result is a buffer that the next call overwrites (the caller may modify it).
        """
        (hd,) = self._hess(x, p, np.full(1, scale), lam_g)
        n, nz = self.n, self.nz
        if self._h_block is not None:
            up, low, off, up_l, low_l, off_l = self._h_block
            if self._h_buffer is None:
                self._h_buffer = np.zeros((n, nz * nz))
            H2 = self._h_buffer
            m = up.size * (n - 1)
            riccati_c.scatter_blocks(hd, H2, n=n - 1, nz=nz, up=up, low=low, off=off)
            H2[n - 1] = 0.0
            H2[n - 1, up_l] = hd[m:]
            H2[n - 1, low_l] = hd[m:][off_l]
            return H2.reshape(n, nz, nz)
        H = np.zeros(n * nz * nz)
        H[self._h_up] = hd
        H[self._h_low] = hd[self._h_off]
        return H.reshape(n, nz, nz)


__all__ = ["Blocks", "StageStructure"]
