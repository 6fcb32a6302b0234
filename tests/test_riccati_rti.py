"""The real-time iteration (issue 23): one Newton step of the barrier problem per control
step from the shifted primal-dual point, its multipliers carried over, every taken step
strictly inside the bounds and feasible."""

from __future__ import annotations

import numpy as np
import pytest
from _optimiser_helpers import lateral_pulse_reference, real_robot
from rms_planner.ocp.outcome import infeasibility
from rms_planner.ocp.problem import JointLimits
from rms_planner.ocp.solve import solve_nlp
from rms_planner.ocp.solvers.riccati.rti import RealTimeIteration
from rms_planner.ocp.solvers.riccati.solver import stage_structure
from rms_planner.ocp.stage import StageLayout
from rms_planner.offline import planner, receding_windows
from rms_planner.offline.receding import WindowModel
from rms_planner.reference.preprocess import prepare_reference

W = 51  # samples of the test window (0.6 s)


@pytest.fixture(scope="module")
def robot():
    return real_robot()


@pytest.fixture(scope="module")
def windows(robot) -> receding_windows.Windows:
    layout = StageLayout(tuned=False, n_filter=0, n_rate=1, jerk=True)
    library = planner._library(robot, layout, None)
    model = WindowModel(library, JointLimits.from_robot(robot), None, 0.3, 0.3, 0.8)
    ride = lateral_pulse_reference(2.0, peak_lateral_m_s2=1.0, peak_yaw_rad_s=0.25)
    return receding_windows.Windows(prepare_reference(ride), None, model, "oracle")


def _window(windows: receding_windows.Windows, robot, start: int, state=None):
    state = (robot.q_start, np.zeros(7), np.zeros(7)) if state is None else state
    return windows.nlp(windows.data(start, W, state, None))


def _converged(nlp, x0):
    return solve_nlp(nlp, "riccati", x0, max_iterations=500, tolerance=1e-6, objective_scale=1e3)


def _rest(windows: receding_windows.Windows, robot, nlp):
    q = np.tile(robot.q_start, (W, 1))
    return nlp.pack((q, np.zeros_like(q), np.zeros_like(q)), 0.3, 0.3)


def test_repeated_steps_on_one_window_converge_to_its_optimum(windows, robot) -> None:
    nlp = _window(windows, robot, 40)  # the pulse is under way: the rest is not optimal
    x_rest = _rest(windows, robot, nlp)
    best = _converged(nlp, x_rest)
    assert best.success
    it = RealTimeIteration(stage_structure(nlp), mu=1e-7, tolerance=1e-6)
    it.initialise(nlp, x_rest, steps=0)
    f0 = float(nlp_objective(nlp, x_rest))
    assert f0 > best.objective * 1.5  # far from the optimum at the start
    objectives = []
    for _ in range(60):
        step = it.step(nlp)
        assert step.feasible and step.infeasibility <= 1e-6
        assert infeasibility(nlp, step.x, nlp_g(nlp, step.x)) <= 1e-6
        # strictly inside the jerk (and every other variable) bound
        assert np.all(step.x > nlp.lbx) and np.all(step.x < nlp.ubx)
        objectives.append(step.objective)
    # the fixed point is the barrier problem's solution (mu 1e-7: its share is 0.2 %)
    assert objectives[-1] == pytest.approx(best.objective, rel=5e-3)
    assert objectives[-1] < objectives[10] < objectives[0]


def test_a_shift_moves_the_multipliers_with_the_stages(windows, robot) -> None:
    nlp = _window(windows, robot, 40)
    sol = _converged(nlp, _rest(windows, robot, nlp))
    st = stage_structure(nlp)
    it = RealTimeIteration(st, mu=1e-8)
    it.initialise(nlp, sol.x, steps=2)
    zl, y = st.stage_view(it.zl).copy(), it.y.copy()
    s_old = dict(zip(st.in_stage.tolist(), it.s.tolist(), strict=True))
    m = 3
    z = st.stage_view(sol.x)
    lay = windows.layout
    nxt = _window(windows, robot, 40 + m, (z[m, lay.q], z[m, lay.qd], z[m, lay.a]))
    shifted = np.zeros_like(z)
    shifted[: W - m] = z[m:]
    shifted[W - m :, : st.nx] = z[-1, : st.nx]
    it.shift(nxt, st.flat(shifted), m)
    keep = W - 1 - m
    new_zl = st.stage_view(it.zl)
    assert np.array_equal(new_zl[:keep], zl[m : W - 1])
    assert np.array_equal(it.y[st.gap_rows[:keep]], y[st.gap_rows[m:]])
    carried = [i for i, k in enumerate(st.in_stage.tolist()) if k + m in s_old and it.carried[i]]
    assert carried, "no slack carried"
    for i in carried:
        assert it.s[i] == s_old[int(st.in_stage[i]) + m]
    step = it.step(nxt)
    assert step.feasible


def nlp_objective(nlp, x):
    """The NLP's objective at x (through its own function)."""
    return float(nlp.grad_f(x, nlp.p_value)[0])


def nlp_g(nlp, x):
    """The NLP's constraints at x."""
    return np.asarray(nlp.jac_g(x, nlp.p_value)[0]).reshape(-1)
