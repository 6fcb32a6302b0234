"""Comparison report: standstill vs. online vs. offline planning (SPEC §9, §10).

For each manoeuvre (the shipped bags, or the bags given on the command line) the report
has one row per method:

* ``standstill``: the robot rests in the online start pose (the cost of not moving);
* ``online``: the online planner (washout + one QP per 12 ms step, causal);
* ``offline_k21``: the offline optimum with a B-spline of k = 21 knots per axis, warm
  started from the online solution (thesis §5.3);
* ``offline_k43``: k* = 2k + 1 = 43 knots, warm started from the k = 21 optimum (§5.6);
* ``offline_full``: one acceleration per 12 ms sample, warm started from the online
  solution;
* ``offline_full_tuned``: full resolution with the start pose, alpha and beta free and
  gamma = 0.2 (§5.5), warm started from ``offline_full``.

All rows of a case except the tuned one use the thesis's weights alpha = beta = 0.3,
gamma = 0.8 and the same fixed start pose (the online planner's). Every row is evaluated
by the same independent code: :func:`rms_planner.verify.perceived_motion` (numeric
Pinocchio) for what the occupant feels, :func:`rms_planner.cost.evaluate_cost` for the
cost, :func:`rms_planner.verify.verify_trajectory` for limit use and violations; the
optimiser's own objective value is never used. The tuned row is evaluated with its own
alpha, beta, gamma = 0.2 and the tuning term (eq. 5.3) as ``cost``, and additionally with
the common weights as ``cost_common_weights``.

Signals compared per axis (RMS error and Pearson correlation): the specific force against
the reference specific force, the angular velocity against the 0.4 Hz high-passed
reference angular velocity (the signal the cost compares with). A correlation is ``null``
when one of the two signals is constant.

Outputs in ``--out DIR``: ``report.md`` (tables), ``results.json`` (one object per case and
method), and PNG plots ``<case>_<method>.png`` of reference vs. perceived motion per axis
(like the thesis's Fig. 5.6-5.12) plus ``<case>_overview.png`` with all methods.

Usage::

    ros2 run rms_planner compare --out report/          # the three shipped manoeuvres
    python -m rms_planner.compare --bag my_drive --out report/
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from rms_planner import JOINT_NAMES
from rms_planner.cost import evaluate_cost
from rms_planner.errors import RmsError
from rms_planner.online import OnlineConfig, load_online_config, plan_online
from rms_planner.paths import bags_dir
from rms_planner.preprocess import prepare_reference
from rms_planner.verify import perceived_motion, verify_trajectory

if TYPE_CHECKING:
    from rms_planner.options import PlannerOptions
    from rms_planner.reference import MotionReference
    from rms_planner.robot import RobotModel

METHODS: tuple[str, ...] = (
    "standstill",
    "online",
    "offline_k21",
    "offline_k43",
    "offline_full",
    "offline_full_tuned",
)
"""Rows of a case, in report order."""

SHIPPED_CASES: tuple[str, ...] = ("overtaking_10mps", "overtaking_18mps", "landing_impact")
"""The manoeuvres shipped in ``bags/``."""

COMMON_ALPHA = 0.3
COMMON_BETA = 0.3
COMMON_GAMMA = 0.8
"""The weights of every row but the tuned one (thesis Table 5.1)."""

TUNED_GAMMA = 0.2
"""gamma of the tuned row (thesis §5.5.2)."""

AXES = ("x", "y", "z")


@dataclass(frozen=True)
class CompareSettings:
    """What to run and how hard the offline solver may try.

    Attributes:
        methods: the rows to compute (a subset of :data:`METHODS`, in that order).
        max_iterations: solver iteration limit per offline solve (None: planner default).
        max_time_s: wall-clock limit per offline solve, s (None: none).
        online_config: the online planner's configuration (None: config/online.yaml).
    """

    methods: tuple[str, ...] = METHODS
    max_iterations: int | None = None
    max_time_s: float | None = None
    online_config: OnlineConfig | None = None


@dataclass
class MethodRow:
    """One row of the report: a method's trajectory on a case, evaluated independently.

    The JSON object of a row (:meth:`as_json`) has the keys ``case``, ``method``, ``cost``,
    ``terms``, ``rmse``, ``correlation``, ``peak_limit_use``, ``violations``,
    ``compute_time_s`` plus ``weights``, ``extra`` and ``error``.
    """

    case: str
    method: str
    cost: float | None = None
    terms: dict[str, float] = field(default_factory=dict)
    rmse: dict[str, list[float]] = field(default_factory=dict)
    correlation: dict[str, list[float | None]] = field(default_factory=dict)
    peak_limit_use: dict[str, Any] = field(default_factory=dict)
    violations: int | None = None
    compute_time_s: float | None = None
    weights: dict[str, float] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
    perceived_specific_force: NDArray[np.float64] | None = None
    perceived_angular_velocity: NDArray[np.float64] | None = None

    def as_json(self) -> dict[str, Any]:
        """The row as a JSON-ready dict (no arrays)."""
        return {
            "case": self.case,
            "method": self.method,
            "cost": self.cost,
            "terms": self.terms,
            "rmse": self.rmse,
            "correlation": self.correlation,
            "peak_limit_use": self.peak_limit_use,
            "violations": self.violations,
            "compute_time_s": self.compute_time_s,
            "weights": self.weights,
            "extra": self.extra,
            "error": self.error,
        }


@dataclass(frozen=True)
class MethodTrajectory:
    """A joint trajectory to evaluate and how it was obtained."""

    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    compute_time_s: float
    alpha: float = COMMON_ALPHA
    beta: float = COMMON_BETA
    gamma: float = COMMON_GAMMA
    tuned: bool = False
    extra: dict[str, Any] = field(default_factory=dict)


def _pearson(a: NDArray[np.float64], b: NDArray[np.float64]) -> float | None:
    sa, sb = float(np.std(a)), float(np.std(b))
    if sa < 1e-12 or sb < 1e-12:
        return None
    return float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))


def evaluate_trajectory(
    case: str,
    method: str,
    reference: MotionReference,
    robot: RobotModel,
    trajectory: MethodTrajectory,
) -> MethodRow:
    """Evaluate one trajectory with the independent code (perceived motion, cost, limits).

    Args:
        case: the case name (bag name).
        method: the method name.
        reference: the motion reference.
        robot: the robot model.
        trajectory: the joint trajectory and the weights to evaluate it with.

    Returns:
        The filled row (perceived signals kept for the plots).
    """
    prepared = prepare_reference(reference)
    f_p, w_p = perceived_motion(robot, trajectory.q, trajectory.qd, trajectory.qdd)
    f_ref = prepared.specific_force_head
    w_ref = prepared.angular_velocity_filtered
    terms = evaluate_cost(
        f_ref,
        w_ref,
        f_p,
        w_p,
        reference.dt_s,
        trajectory.alpha,
        trajectory.beta,
        trajectory.gamma,
        tuning=trajectory.tuned,
    )
    report = verify_trajectory(robot, reference.dt_s, trajectory.q, trajectory.qd, trajectory.qdd)
    extra = dict(trajectory.extra)
    if trajectory.tuned:
        common = evaluate_cost(
            f_ref, w_ref, f_p, w_p, reference.dt_s, COMMON_ALPHA, COMMON_BETA, COMMON_GAMMA
        )
        extra["cost_common_weights"] = common.total
    terms_dict = terms.as_dict()
    terms_dict.pop("total")
    peak = {
        "position": [float(v) for v in report.position_use],
        "velocity": [float(v) for v in report.velocity_use],
        "acceleration": [float(v) for v in report.acceleration_use],
        "max": float(
            max(
                np.max(report.position_use),
                np.max(report.velocity_use),
                np.max(report.acceleration_use),
            )
        ),
        "joints": list(JOINT_NAMES),
    }
    return MethodRow(
        case=case,
        method=method,
        cost=terms.total,
        terms=terms_dict,
        rmse={
            "specific_force": [float(v) for v in np.sqrt(np.mean((f_p - f_ref) ** 2, axis=0))],
            "angular_velocity": [float(v) for v in np.sqrt(np.mean((w_p - w_ref) ** 2, axis=0))],
        },
        correlation={
            "specific_force": [_pearson(f_p[:, i], f_ref[:, i]) for i in range(3)],
            "angular_velocity": [_pearson(w_p[:, i], w_ref[:, i]) for i in range(3)],
        },
        peak_limit_use=peak,
        violations=int(report.n_violations),
        compute_time_s=float(trajectory.compute_time_s),
        weights={
            "alpha": float(trajectory.alpha),
            "beta": float(trajectory.beta),
            "gamma": float(trajectory.gamma),
            "tuned": bool(trajectory.tuned),
        },
        extra=extra,
        perceived_specific_force=f_p,
        perceived_angular_velocity=w_p,
    )


def _plan_offline(
    reference: MotionReference, robot: RobotModel, options: PlannerOptions
) -> MethodTrajectory:
    """Run the offline planner and take its trajectory (not its objective value).

    The compute time is the wall time of the whole ``plan`` call (set-up, code
    generation, solve, the planner's own verification).
    """
    from rms_planner.planner import plan  # noqa: PLC0415

    start = time.perf_counter()
    result = plan(reference, options, robot=robot)
    elapsed = time.perf_counter() - start
    return MethodTrajectory(
        q=np.asarray(result.q, float),
        qd=np.asarray(result.qd, float),
        qdd=np.asarray(result.qdd, float),
        compute_time_s=elapsed,
        alpha=float(result.alpha),
        beta=float(result.beta),
        gamma=float(result.gamma),
        tuned=bool(options.tune_alpha_beta),
        extra={
            "solver": str(result.solver),
            "solver_success": bool(result.solver_success),
            "status": str(result.status),
            "iterations": int(result.iterations),
            "solve_time_s": float(result.solve_time_s),
            "setup_time_s": float(result.setup_time_s),
            "discretisation": str(result.discretisation),
            "n_variables": int(result.n_variables),
            "q0": [float(v) for v in result.q0],
        },
    )


def run_case(
    case: str,
    reference: MotionReference,
    robot: RobotModel,
    settings: CompareSettings | None = None,
    *,
    log: Callable[[str], None] | None = None,
) -> list[MethodRow]:
    """Compute and evaluate every requested method on one reference.

    A method that fails (solver error, invalid options) gives a row with ``error`` set
    and no numbers; the other rows are still computed. Methods whose warm start failed
    are skipped with an error row.

    Args:
        case: case name.
        reference: the motion reference.
        robot: the robot model.
        settings: methods and solver limits.
        log: progress messages (e.g. ``print``); None for silence.

    Returns:
        The rows in :data:`METHODS` order.
    """
    from rms_planner.options import PlannerOptions  # noqa: PLC0415

    cfg = settings if settings is not None else CompareSettings()
    unknown = [m for m in cfg.methods if m not in METHODS]
    if unknown:
        msg = f"methods: unknown method(s) {unknown}; expected a subset of {METHODS}"
        raise RmsError(msg)
    say = log or (lambda _msg: None)
    online_config = cfg.online_config if cfg.online_config is not None else load_online_config()
    n = reference.n_samples
    trajectories: dict[str, MethodTrajectory] = {}
    rows: list[MethodRow] = []

    say(f"[{case}] online planner ({n} steps)")
    online = plan_online(reference, robot, config=online_config)
    q0 = online.q0
    online_trajectory = MethodTrajectory(
        q=online.q,
        qd=online.qd,
        qdd=online.qdd,
        compute_time_s=online.compute_time_s,
        extra={
            "step_time_mean_s": online.mean_step_time_s,
            "step_time_max_s": online.max_step_time_s,
            "step_time_p99_s": float(np.percentile(online.step_times_s, 99.0)),
            "step_cpu_time_mean_s": float(np.mean(online.step_cpu_times_s)),
            "step_cpu_time_max_s": float(np.max(online.step_cpu_times_s)),
            "n_qp_failures": online.n_qp_failures,
        },
    )
    trajectories["online"] = online_trajectory

    limits: dict[str, Any] = {}
    if cfg.max_iterations is not None:
        limits["max_iterations"] = int(cfg.max_iterations)
    if cfg.max_time_s is not None:
        limits["max_time_s"] = float(cfg.max_time_s)
    common = PlannerOptions(
        alpha=COMMON_ALPHA,
        beta=COMMON_BETA,
        gamma=COMMON_GAMMA,
        start_configuration=tuple(float(v) for v in q0),
        **limits,
    )

    def warm(source: str) -> dict[str, Any]:
        t = trajectories[source]
        return {"warm_start": "supplied", "warm_start_trajectory": (t.q, t.qd, t.qdd)}

    plans: dict[str, tuple[str, Callable[[], PlannerOptions]]] = {
        "offline_k21": (
            "online",
            lambda: replace(
                common, discretisation="bspline", bspline_knots=21, solver="ipopt", **warm("online")
            ),
        ),
        "offline_k43": (
            "offline_k21",
            lambda: replace(
                common,
                discretisation="bspline",
                bspline_knots=43,
                solver="ipopt",
                **warm("offline_k21"),
            ),
        ),
        "offline_full": (
            "online",
            lambda: replace(common, discretisation="full", solver="ipopt", **warm("online")),
        ),
        "offline_full_tuned": (
            "offline_full",
            lambda: replace(
                common,
                gamma=TUNED_GAMMA,
                alpha=0.9,
                beta=0.9,
                tune_alpha_beta=True,
                optimise_start=True,
                discretisation="full",
                solver="ipopt",
                **warm("offline_full"),
            ),
        ),
    }

    for method in METHODS:
        if method not in cfg.methods:
            continue
        if method == "standstill":
            still = np.tile(q0, (n, 1))
            zeros = np.zeros((n, len(JOINT_NAMES)))
            rows.append(
                evaluate_trajectory(
                    case,
                    method,
                    reference,
                    robot,
                    MethodTrajectory(still, zeros, zeros.copy(), 0.0),
                )
            )
            continue
        if method == "online":
            rows.append(evaluate_trajectory(case, method, reference, robot, online_trajectory))
            continue
        source, make_options = plans[method]
        if source not in trajectories:
            rows.append(
                MethodRow(
                    case=case, method=method, error=f"needs the {source} result as warm start"
                )
            )
            continue
        say(f"[{case}] {method}")
        try:
            trajectory = _plan_offline(reference, robot, make_options())
        except RmsError as exc:
            rows.append(MethodRow(case=case, method=method, error=str(exc)))
            continue
        trajectories[method] = trajectory
        rows.append(evaluate_trajectory(case, method, reference, robot, trajectory))
    return rows


# --------------------------------------------------------------------------- output


def _fmt(value: float | None, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}"


def _fmt_list(values: Sequence[float | None], digits: int = 2) -> str:
    return " / ".join(_fmt(v, digits) for v in values)


def _peak(peak: dict[str, Any]) -> str:
    if not peak:
        return "–"
    return " / ".join(_fmt(max(peak[k]), 2) for k in ("position", "velocity", "acceleration"))


def markdown_report(cases: list[tuple[str, MotionReference, list[MethodRow]]]) -> str:
    """The report as Markdown: per case a cost table and a tracking table."""
    lines = [
        "# Online vs. offline planning",
        "",
        "Every row is evaluated by the same independent code (numeric Pinocchio perceived "
        "motion, `rms_planner.cost.evaluate_cost`, `rms_planner.verify.verify_trajectory`). "
        f"Weights alpha = beta = {COMMON_ALPHA}, gamma = {COMMON_GAMMA} for all rows but "
        f"`offline_full_tuned` (alpha, beta, start pose free, gamma = {TUNED_GAMMA}; its "
        "cost includes the tuning term (1/alpha - 1) + (1/beta - 1); `cost @ common` is the "
        "same trajectory under the common weights). Angular velocity is compared with the "
        "0.4 Hz high-passed reference. Correlations are Pearson's r (– when a signal is "
        "constant). Peak use: 1.0 = at a limit.",
        "",
        "For comparison, the thesis (Table 5.3, overtaking at 10 m/s, same weights): online "
        "6.795, offline SQP with k = 21 from the online solution 0.396 (5.8 % of online).",
        "",
        "## Summary (cost, alpha = beta = 0.3, gamma = 0.8)",
        "",
        "| case | standstill | online | offline_k21 | offline_k43 | offline_full "
        "| offline_full / online | online violations | online step time mean / max [ms] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for case, _, rows in cases:
        by_method = {r.method: r for r in rows if r.error is None}

        def cost_of(method: str, by: dict[str, MethodRow] = by_method) -> float | None:
            row = by.get(method)
            return None if row is None else row.cost

        online_cost, full_cost = cost_of("online"), cost_of("offline_full")
        ratio = (
            f"{100.0 * full_cost / online_cost:.1f} %"
            if online_cost and full_cost is not None
            else "–"
        )
        online_row = by_method.get("online")
        timing = (
            f"{1e3 * online_row.extra['step_time_mean_s']:.3f} / "
            f"{1e3 * online_row.extra['step_time_max_s']:.3f}"
            if online_row is not None
            else "–"
        )
        lines.append(
            f"| {case} | {_fmt(cost_of('standstill'))} | {_fmt(online_cost)} | "
            f"{_fmt(cost_of('offline_k21'))} | {_fmt(cost_of('offline_k43'))} | "
            f"{_fmt(full_cost)} | {ratio} | "
            f"{online_row.violations if online_row is not None else '–'} | {timing} |"
        )
    lines.append("")
    for case, reference, rows in cases:
        lines += [
            f"## {case}",
            "",
            f"{reference.n_samples} samples, {reference.duration_s:.2f} s.",
            "",
            "| method | cost | a_abs | a_dir | w_abs | w_dir | tuning | cost @ common "
            "| % of online | peak use q / qd / qdd | violations | compute time [s] |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        online_cost = next((r.cost for r in rows if r.method == "online"), None)
        for r in rows:
            if r.error is not None:
                lines.append(f"| {r.method} | failed: {r.error} |" + " |" * 10)
                continue
            common = r.extra.get("cost_common_weights", r.cost)
            share = (
                100.0 * common / online_cost
                if online_cost and common is not None and r.method != "online"
                else None
            )
            lines.append(
                f"| {r.method} | {_fmt(r.cost)} | {_fmt(r.terms.get('a_abs'))} | "
                f"{_fmt(r.terms.get('a_dir'))} | {_fmt(r.terms.get('w_abs'))} | "
                f"{_fmt(r.terms.get('w_dir'))} | {_fmt(r.terms.get('tuning'))} | "
                f"{_fmt(common)} | {_fmt(share, 1)} | "
                f"{_peak(r.peak_limit_use)} | {r.violations} | "
                f"{_fmt(r.compute_time_s, 2)} |"
            )
        lines += [
            "",
            "| method | RMSE f x/y/z [m/s²] | r f x/y/z | RMSE ω x/y/z [rad/s] | r ω x/y/z |",
            "|---|---|---|---|---|",
        ]
        for r in rows:
            if r.error is not None:
                continue
            lines.append(
                f"| {r.method} | {_fmt_list(r.rmse['specific_force'])} | "
                f"{_fmt_list(r.correlation['specific_force'])} | "
                f"{_fmt_list(r.rmse['angular_velocity'], 3)} | "
                f"{_fmt_list(r.correlation['angular_velocity'])} |"
            )
        online_row = next((r for r in rows if r.method == "online" and r.error is None), None)
        if online_row is not None:
            lines += [
                "",
                f"Online planner per-step time: mean "
                f"{1e3 * online_row.extra['step_time_mean_s']:.3f} ms, 99th percentile "
                f"{1e3 * online_row.extra['step_time_p99_s']:.3f} ms, max "
                f"{1e3 * online_row.extra['step_time_max_s']:.3f} ms (period 12 ms); CPU time "
                f"per step mean {1e3 * online_row.extra['step_cpu_time_mean_s']:.3f} ms, max "
                f"{1e3 * online_row.extra['step_cpu_time_max_s']:.3f} ms.",
            ]
        for r in rows:
            if r.error is None and "status" in r.extra:
                lines.append(
                    f"`{r.method}`: {r.extra['solver']} {r.extra['discretisation']}, "
                    f"{r.extra['n_variables']} variables, {r.extra['iterations']} iterations, "
                    f"status {r.extra['status']} (converged: {r.extra['solver_success']})."
                )
        tuned = next(
            (r for r in rows if r.method == "offline_full_tuned" and r.error is None), None
        )
        if tuned is not None:
            lines.append(
                f"Tuned weights: alpha = {tuned.weights['alpha']:.4f}, "
                f"beta = {tuned.weights['beta']:.4f}, gamma = {tuned.weights['gamma']}."
            )
        lines += [
            "",
            *(f"![{case} {r.method}]({case}_{r.method}.png)" for r in rows if r.error is None),
            "",
        ]
    return "\n".join(lines) + "\n"


def plot_case(
    out_dir: Path, case: str, reference: MotionReference, rows: list[MethodRow]
) -> list[Path]:
    """Write the PNG plots of one case: one per method and an overview of all methods.

    Returns:
        The written paths.
    """
    import matplotlib  # noqa: PLC0415

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    prepared = prepare_reference(reference)
    t = reference.t_s
    refs = (prepared.specific_force_head, prepared.angular_velocity_filtered)
    labels = ("specific force {} [m/s²]", "angular velocity {} [rad/s]")
    written = []
    good = [r for r in rows if r.error is None and r.perceived_specific_force is not None]
    for row in [*good, None]:
        fig, axes = plt.subplots(3, 2, figsize=(11, 7.5), sharex=True)
        for col, (ref_signal, label) in enumerate(zip(refs, labels, strict=True)):
            for i, axis in enumerate(AXES):
                ax = axes[i, col]
                ax.plot(t, ref_signal[:, i], color="black", lw=1.6, label="reference")
                for r in [row] if row is not None else good:
                    signal = (
                        r.perceived_specific_force if col == 0 else r.perceived_angular_velocity
                    )
                    ax.plot(t, signal[:, i], lw=1.0, label=r.method)  # type: ignore[index]
                ax.set_ylabel(label.format(axis), fontsize=8)
                ax.grid(alpha=0.3)
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        axes[0, 0].legend(fontsize=7, loc="best")
        title = row.method if row is not None else "all methods"
        cost = f", cost {row.cost:.3f}" if row is not None and row.cost is not None else ""
        fig.suptitle(f"{case}: reference vs. perceived ({title}{cost})")
        fig.tight_layout()
        name = f"{case}_{row.method if row is not None else 'overview'}.png"
        path = out_dir / name
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


def write_outputs(
    out_dir: Path, cases: list[tuple[str, MotionReference, list[MethodRow]]]
) -> dict[str, Path | list[Path]]:
    """Write report.md, results.json and the PNG plots into ``out_dir`` (created)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    plots: list[Path] = []
    for case, reference, rows in cases:
        plots += plot_case(out_dir, case, reference, rows)
    md = out_dir / "report.md"
    md.write_text(markdown_report(cases), encoding="utf-8")
    js = out_dir / "results.json"
    js.write_text(
        json.dumps([r.as_json() for _, _, rows in cases for r in rows], indent=2) + "\n",
        encoding="utf-8",
    )
    return {"markdown": md, "json": js, "plots": plots}


def _load_cases(bags: Sequence[Path], topic: str | None) -> list[tuple[str, MotionReference]]:
    from rms_planner.reference_io import read_reference  # noqa: PLC0415

    out = []
    for bag in bags:
        reference = read_reference(bag, topic=topic)
        out.append((Path(bag).name, reference))
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: ``compare [--bag BAG ...] [--shipped] [--out DIR] ...``."""
    parser = argparse.ArgumentParser(
        prog="compare",
        description="Compare standstill, online and offline planning on manoeuvres "
        "(Markdown + JSON + PNG into --out).",
    )
    parser.add_argument(
        "--bag",
        action="append",
        type=Path,
        default=[],
        help="a rosbag2 bag (or reference file) to compare; repeatable. Without --bag "
        "the shipped manoeuvres are used.",
    )
    parser.add_argument(
        "--shipped", action="store_true", help="also the shipped manoeuvres when --bag is given"
    )
    parser.add_argument("--topic", default=None, help="reference topic in the bags")
    parser.add_argument("--out", type=Path, default=Path("compare_report"), help="output dir")
    parser.add_argument(
        "--methods",
        default=",".join(METHODS),
        help=f"comma-separated subset of {','.join(METHODS)}",
    )
    parser.add_argument("--max-iterations", type=int, default=None, help="per offline solve")
    parser.add_argument("--max-time", type=float, default=None, help="s per offline solve")
    parser.add_argument("--online-config", type=Path, default=None, help="online.yaml to use")
    args = parser.parse_args(argv)

    from rms_planner.robot import load_robot  # noqa: PLC0415

    try:
        bags = list(args.bag)
        if not bags or args.shipped:
            bags = [bags_dir() / name for name in SHIPPED_CASES] + bags
        methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
        settings = CompareSettings(
            methods=methods,
            max_iterations=args.max_iterations,
            max_time_s=args.max_time,
            online_config=load_online_config(args.online_config),
        )
        robot = load_robot()
        cases = []
        for case, reference in _load_cases(bags, args.topic):
            rows = run_case(case, reference, robot, settings, log=print)
            cases.append((case, reference, rows))
        written = write_outputs(args.out, cases)
    except RmsError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {written['markdown']}, {written['json']} and {len(written['plots'])} plots")
    return 0


if __name__ == "__main__":
    sys.exit(main())
