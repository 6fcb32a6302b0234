"""The stage-structured solver ``riccati``: its linear algebra against dense solves written
here independently (scipy.sparse KKT systems), its index maps against the NLP's own sparse
derivatives, and its optimum against IPOPT's on the same NLP."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg
from _optimiser_helpers import lateral_pulse_reference, real_robot
from rms_planner.errors import SolverError
from rms_planner.ocp.solve import solve_nlp
from rms_planner.ocp.solvers.riccati import clib as riccati_c
from rms_planner.ocp.solvers.riccati import inertia, stage_qp
from rms_planner.ocp.solvers.riccati.structure import StageStructure
from rms_planner.offline.options import PlannerOptions, resolved_solver
from rms_planner.offline.planner import build_problem, plan

DT = 0.012
NX, NU = 21, 7
NZ = NX + NU


def _integrator() -> np.ndarray:
    """[A B] of the bounded-jerk stage (q, qd, a; jerk), built from the formulas."""
    i7 = np.eye(7)
    a = np.block(
        [
            [i7, DT * i7, DT**2 / 2 * i7],
            [0 * i7, i7, DT * i7],
            [0 * i7, 0 * i7, i7],
        ]
    )
    b = np.vstack([DT**3 / 6 * i7, DT**2 / 2 * i7, DT * i7])
    return np.hstack([a, b])


def _random_qp(n: int, *, free_start: bool, seed: int = 0) -> stage_qp.StageQp:
    rng = np.random.default_rng(seed)
    m = rng.standard_normal((n, NZ, NZ)) * 0.1
    H = np.einsum("kij,klj->kil", m, m) + 0.05 * np.eye(NZ)
    start = np.eye(NZ)[7:21] if free_start else np.eye(NZ)[:21]
    return stage_qp.StageQp(
        H=H,
        h=rng.standard_normal((n, NZ)),
        AB=np.repeat(_integrator()[None], n - 1, axis=0),
        c=rng.standard_normal((n - 1, NX)) * 1e-3,
        G={0: start, n - 1: np.eye(NZ)[7:21]},
        d={0: rng.standard_normal(start.shape[0]) * 0.1, n - 1: np.zeros(14)},
    )


def _dense(qp: stage_qp.StageQp) -> tuple[np.ndarray, np.ndarray]:
    """The same QP as one sparse KKT system: (z (n, nz), gap multipliers (n - 1, nx))."""
    n = qp.n
    n_var = (n - 1) * NZ + NX
    hess = scipy.sparse.block_diag([qp.H[k] for k in range(n - 1)] + [qp.H[-1][:NX, :NX]])
    rows, rhs = [], []
    for k in range(n - 1):  # A x + B u - x_k+1 = -c
        r = scipy.sparse.lil_matrix((NX, n_var))
        r[:, k * NZ : (k + 1) * NZ] = qp.AB[k]
        r[:, (k + 1) * NZ : (k + 1) * NZ + NX] = -np.eye(NX)
        rows.append(r)
        rhs.append(-qp.c[k])
    for k, g in qp.G.items():
        r = scipy.sparse.lil_matrix((g.shape[0], n_var))
        width = NZ if k < n - 1 else NX
        r[:, k * NZ : k * NZ + width] = g[:, :width]
        rows.append(r)
        rhs.append(qp.d[k])
    cons = scipy.sparse.vstack(rows).tocsr()
    kkt = scipy.sparse.bmat([[hess, cons.T], [cons, None]]).tocsc()
    grad = np.concatenate([qp.h[k] for k in range(n - 1)] + [qp.h[-1][:NX]])
    sol = scipy.sparse.linalg.spsolve(kkt, np.concatenate([-grad, *rhs]))
    z = np.zeros((n, NZ))
    z.reshape(-1)[:n_var] = sol[:n_var]
    return z, sol[n_var : n_var + (n - 1) * NX].reshape(n - 1, NX)


@pytest.mark.parametrize("n", [3, 5, 60])
@pytest.mark.parametrize("free_start", [False, True])
def test_stage_qp_equals_the_dense_kkt_solution(n: int, free_start: bool) -> None:
    qp = _random_qp(n, free_start=free_start)
    sol = stage_qp.solve(qp)
    z, lam = _dense(qp)
    assert np.max(np.abs(sol.z - z)) < 1e-8 * max(1.0, np.abs(z).max())
    assert np.max(np.abs(sol.lam - lam)) < 1e-7 * max(1.0, np.abs(lam).max())
    assert stage_qp.residual(qp, sol) < 1e-8


def test_riccati_recursion_names_the_stage_that_is_not_convex() -> None:
    qp = _random_qp(40, free_start=False)
    H = qp.H[1:30].copy()
    H[17, NX:, NX:] -= 50.0 * np.eye(NU)
    failed, *_ = riccati_c.backward(
        H, qp.h[1:30], qp.AB[1:30].copy(), qp.c[1:30].copy(), P_end=np.eye(NX), p_end=np.zeros(NX)
    )
    assert failed == 17


def test_stage_qp_refuses_a_hessian_that_needs_regularising() -> None:
    qp = _random_qp(60, free_start=False)
    qp.H[30] -= 20.0 * np.eye(NZ)
    with pytest.raises(stage_qp.NotConvex):
        stage_qp.solve(qp)
    qp.H[30] += 40.0 * np.eye(NZ)  # convex again: solved
    assert stage_qp.residual(qp, stage_qp.solve(qp)) < 1e-8


def test_regularisation_scaling_is_each_components_median_curvature_with_a_floor() -> None:
    diag = np.array([4.0, 1.0, 1e-6, 0.0])
    H = np.zeros((6, 4, 4))
    H[:, np.arange(4), np.arange(4)] = diag
    H[2, 0, 0] = -400.0  # one stage far off: the median ignores it, |.| reads its size
    H[5] = 0.0  # the last stage (no control) does not count
    d = inertia.regularisation_scaling(H)
    floor = inertia.SCALING_FLOOR * 4.0
    expected = np.array([4.0, 1.0, floor, floor])
    assert d == pytest.approx(expected / expected.mean(), rel=1e-12)
    assert d.mean() == pytest.approx(1.0)
    assert np.all(inertia.regularisation_scaling(np.zeros((3, 4, 4))) == 1.0)


def test_the_inertia_correction_adds_delta_times_the_scaling() -> None:
    qp = _random_qp(30, free_start=False)
    qp.H[12] -= 20.0 * np.eye(NZ)  # not convex: regularised
    scaling = np.r_[np.full(NX, 1.5), np.full(NU, 0.25)]
    prob = SimpleNamespace(st=SimpleNamespace(nz=NZ), qp=lambda _blocks, H, h: qp)
    H0 = qp.H.copy()
    sol, delta, attempts = inertia.solve_step(
        prob,  # type: ignore[arg-type]  # solve_step reads only st.nz and qp()
        None,  # type: ignore[arg-type]
        qp.H,
        qp.h,
        delta_last=0.0,
        regularised_last=False,
        scaling=scaling,
    )
    assert attempts > 1 and delta > 0.0
    added = qp.H - H0
    assert np.allclose(added, np.einsum("k,ij->kij", np.ones(30), np.diag(delta * scaling)))
    z, _ = _dense(qp)  # the regularised QP's own solution
    assert np.allclose(sol.z, z, rtol=1e-7, atol=1e-9)
    qp.H[:] = H0  # the same with delta_w I: the controls get as much as the states
    _, delta_i, _ = inertia.solve_step(
        prob,  # type: ignore[arg-type]
        None,  # type: ignore[arg-type]
        qp.H,
        qp.h,
        delta_last=0.0,
        regularised_last=False,
    )
    assert np.allclose(qp.H - H0, delta_i * np.eye(NZ)[None])


def test_inertia_of_dense_blocks() -> None:
    ok = stage_qp._inertia_ok
    assert ok(np.diag([1.0, 2.0, -1.0]), 2)
    assert not ok(np.diag([1.0, 2.0, -1.0]), 3)
    assert not ok(np.diag([1.0, 0.0, -1.0]), 1)
    saddle = np.array([[0.0, 1.0], [1.0, 0.0]])  # eigenvalues +1, -1 (a 2x2 pivot)
    assert ok(saddle, 1)
    assert not ok(-np.eye(2), 1)


def test_inertia_of_random_kkt_matrices_matches_their_eigenvalues() -> None:
    """The LDL' inertia against numpy's eigenvalues, on permuted saddle-point matrices
    (which make Bunch-Kaufman pick 2x2 pivots, neighbouring ones included)."""
    rng = np.random.default_rng(11)
    two_by_two = 0
    for trial in range(400):
        nv = int(rng.integers(1, 30))
        nc = int(rng.integers(0, nv + 1))
        h = rng.standard_normal((nv, nv))
        shift = float(rng.choice([-1.0, 0.0, 0.5])) * float(rng.uniform(0.0, 5.0))
        h = h @ h.T + shift * np.eye(nv)
        a = rng.standard_normal((nc, nv))
        kkt = np.block([[h, a.T], [a, np.zeros((nc, nc))]])
        perm = rng.permutation(nv + nc) if trial % 2 else np.arange(nv + nc)
        kkt = kkt[np.ix_(perm, perm)]
        eig = np.linalg.eigvalsh(kkt)
        if np.min(np.abs(eig)) < 1e-8:
            continue
        expected = int(np.sum(eig > 0)) == nv and int(np.sum(eig < 0)) == nc
        assert stage_qp._inertia_ok(kkt, nv) == expected, trial
        _, ipiv, _ = scipy.linalg.lapack.dsytrf(kkt, lower=1)
        two_by_two += int(np.sum(ipiv < 0))
    assert two_by_two > 100  # the 2x2 pivots were exercised


@pytest.fixture(scope="module")
def robot():
    return real_robot()


@pytest.fixture(scope="module")
def pulse():
    return lateral_pulse_reference(1.2, peak_lateral_m_s2=1.0, peak_yaw_rad_s=0.25)


def test_stage_blocks_reproduce_the_nlps_sparse_derivatives(robot, pulse) -> None:
    problem = build_problem(pulse, PlannerOptions(alpha=0.3, beta=0.3), robot=robot)
    nlp = problem.nlp
    st = StageStructure(nlp, *nlp.stage_sizes)
    rng = np.random.default_rng(3)
    x = nlp.pack(problem.initial_guess, 0.3, 0.3) + 1e-3 * rng.standard_normal(nlp.n_variables)
    blocks = st.evaluate(x, nlp.p_value)
    v = rng.standard_normal(nlp.n_variables)
    jv = np.asarray(nlp.jac_g(x, nlp.p_value)[1] @ v).reshape(-1)
    vz = st.stage_view(v)
    gap = -np.einsum("kij,kj->ki", blocks.AB, vz[:-1]) + vz[1:, :NX]
    assert np.allclose(jv[st.gap_rows], gap, atol=1e-12)
    assert np.allclose(jv[st.eq_rows], np.einsum("ij,ij->i", blocks.g_eq, vz[st.eq_stage]))
    assert np.allclose(jv[st.in_rows], np.einsum("ij,ij->i", blocks.j_in, vz[st.in_stage]))
    lam = rng.standard_normal(nlp.n_constraints)
    hess = nlp.hess_lag(x, nlp.p_value, 1.0, lam)
    full = scipy.sparse.csc_matrix(hess.sparse())
    full = full + scipy.sparse.triu(full, 1).T
    hv = full @ v
    H = st.hessian(x, nlp.p_value, lam)
    assert np.allclose(st.flat(np.einsum("kij,kj->ki", H, vz)), hv, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize(
    "extra",
    [
        {},
        {"tune_alpha_beta": True, "optimise_start": True, "alpha": 0.5, "beta": 0.5},
        {"jerk_limit": False},
    ],
    ids=["fixed", "tuned_free_start", "held_acceleration"],
)
def test_same_optimum_as_ipopt_when_both_converge(robot, pulse, extra: dict) -> None:
    """With the objective scaled (both converge close to the optimum) the costs agree to 1e-6."""
    options = {"alpha": 0.3, "beta": 0.3, "gamma": 0.8, "objective_scale": 1e3, **extra}
    a = plan(pulse, PlannerOptions(solver="riccati", **options), robot=robot)
    b = plan(pulse, PlannerOptions(solver="ipopt", **options), robot=robot)
    assert a.solver_success and b.solver_success, (a.status, b.status)
    # held accelerations break the jerk limits by design (reported, not played)
    assert a.success == b.success == bool(extra.get("jerk_limit", True))
    assert a.solver == "riccati" and b.solver == "ipopt"
    assert a.cost == pytest.approx(b.cost, rel=1e-6)


def test_vestibular_cost_same_optimum_as_ipopt(robot, pulse) -> None:
    options = {"alpha": 0.3, "beta": 0.3, "gamma": 0.8, "cost": "vestibular"}
    a = plan(pulse, PlannerOptions(solver="riccati", **options), robot=robot)
    b = plan(pulse, PlannerOptions(solver="ipopt", **options), robot=robot)
    assert a.success and b.success
    assert a.cost == pytest.approx(b.cost, rel=1e-6)


def test_auto_is_riccati_for_full_and_ipopt_for_the_bspline(robot, pulse, monkeypatch) -> None:
    assert resolved_solver(PlannerOptions()) == "riccati"
    with monkeypatch.context() as m:  # riccati's recursion needs a compiler
        m.setattr("shutil.which", lambda _name: None)
        assert resolved_solver(PlannerOptions()) == "ipopt"
    assert resolved_solver(PlannerOptions(discretisation="bspline")) == "ipopt"
    assert resolved_solver(PlannerOptions(solver="fatrop")) == "fatrop"
    result = plan(pulse, PlannerOptions(), robot=robot)
    assert result.solver == "riccati" and result.success


def test_riccati_refuses_a_problem_without_the_stage_structure(robot, pulse) -> None:
    problem = build_problem(
        pulse, PlannerOptions(discretisation="bspline", bspline_knots=5), robot=robot
    )
    nlp = problem.nlp
    x0 = nlp.pack(problem.initial_guess, 0.3, 0.3)
    with pytest.raises(SolverError, match="'riccati' needs the stage structure"):
        solve_nlp(nlp, "riccati", x0, max_iterations=10, tolerance=1e-6)


def test_the_interior_point_scales_its_inertia_correction_by_the_objectives_curvature(
    robot, pulse, monkeypatch
) -> None:
    """The thesis cost has no jerk term: the controls' scaling is the floor, the states'
    follows their curvature; the same scaling for every Newton step of the solve."""
    from rms_planner.ocp.solvers.riccati import ipm

    seen: list[np.ndarray] = []  # None as a 0-d object array
    direction = ipm.newton_direction

    def spy(*args, **kwargs):
        seen.append(np.array(kwargs["scaling"]))
        return direction(*args, **kwargs)

    monkeypatch.setattr(ipm, "newton_direction", spy)
    options = PlannerOptions(solver="riccati", alpha=0.3, beta=0.3, gamma=0.8)
    result = plan(pulse, options, robot=robot)  # the default: IPOPT's delta_w I
    assert result.success and len(seen) == result.iterations
    assert all(s.ndim == 0 and s.item() is None for s in seen)
    seen.clear()
    curvature = replace(options, inertia_scaling="curvature")
    result = plan(pulse, curvature, robot=robot)
    assert result.success and len(seen) == result.iterations
    first = seen[0]
    assert all(np.array_equal(s, first) for s in seen)
    assert first.mean() == pytest.approx(1.0)
    controls, states = first[NX:], first[:NX]
    assert np.allclose(controls, first.max() * inertia.SCALING_FLOOR)
    assert states.max() / states.min() > 10.0
