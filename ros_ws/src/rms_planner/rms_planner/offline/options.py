"""Options of one offline planning run: each declared once, and two presets.

Each field of :class:`PlannerOptions` declares one option: its name, type and default,
and in its metadata (an :class:`OptionSpec`; all of them in :data:`OPTION_SPECS`) its
documentation, unit and how it travels as the node parameter ``options.<name>``
(``config/planner.yaml``) and in ``rms_msgs/PlannerOptions``. Generated from it: the
parameters (:meth:`PlannerOptions.from_parameters`, :meth:`PlannerOptions.to_parameters`),
the planner node's parameter declarations and the message conversions
(:mod:`rms_planner.ros.convert`); ``tests/test_optimiser_option_table.py`` checks
``config/planner.yaml`` and the message definition against it. The check of each option
is in :mod:`rms_planner.offline.validation`.

Two presets (:data:`PRESETS`): ``"default"``, ``PlannerOptions()``: the thesis cost with
the weights fixed at alpha = beta = 0.3, gamma = 0.8 and the start pose fixed; ``"demo"``,
``config/planner.yaml``: the demo's tuned run (alpha, beta tuned from 0.9, gamma = 0.2,
the start pose optimised).
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Literal, get_args

from rms_planner.errors import OptionsError
from rms_planner.ocp.codegen import c_compiler
from rms_planner.ocp.problem import Trajectory

if TYPE_CHECKING:
    from rms_planner.reference.model import MotionReference
    from rms_planner.robot.model import RobotModel

Discretisation = Literal["full", "bspline"]
WarmStart = Literal["zero", "online", "supplied"]
CostFunction = Literal["thesis", "vestibular"]
RateBound = Literal["thesis", "perception"]
InertiaScaling = Literal["identity", "curvature"]

SOLVERS: tuple[str, ...] = ("auto", "riccati", "ipopt", "fatrop")
"""NLP solvers the planner can use: ``riccati`` (:mod:`rms_planner.ocp.solvers.riccati.ipm`, this
package's stage-structured interior point), IPOPT and FATROP (both ship with the casadi
wheel), or ``auto``: ``riccati`` for the full discretisation, IPOPT for the B-spline (and
where no C compiler is found: :func:`resolved_solver`)."""

STAGE_SOLVERS: tuple[str, ...] = ("riccati", "fatrop")
"""Solvers that need the stage structure of the full discretisation."""

DISCRETISATIONS: tuple[str, ...] = get_args(Discretisation)
"""Discretisations of the joint accelerations."""

WARM_STARTS: tuple[str, ...] = get_args(WarmStart)
"""Initial guesses of the solver."""

COST_FUNCTIONS: tuple[str, ...] = get_args(CostFunction)
"""What the optimiser minimises (:mod:`rms_planner.judge.cost`)."""

RATE_BOUNDS: tuple[str, ...] = get_args(RateBound)
"""The T_lower rate bound: the thesis's 3 deg/s on the norm, or per head axis."""

INERTIA_SCALINGS: tuple[str, ...] = get_args(InertiaScaling)
"""How ``riccati``'s inertia correction regularises the stage variables
(:func:`rms_planner.ocp.solvers.riccati.inertia.regularisation_scaling`)."""

Planning = Literal["full", "receding"]
PLANNINGS: tuple[str, ...] = get_args(Planning)
"""One problem over the whole ride, or window by window (:mod:`rms_planner.offline.receding`)."""

WarmStartProvider = Callable[["MotionReference", "RobotModel"], Trajectory]
"""Produces an initial trajectory (q, qd, qdd) for a reference, e.g. the online planner."""

OPTION_PREFIX = "options."
"""The planner node's parameters ``options.<name>`` hold the options' defaults."""

ParameterType = Literal["double", "integer", "bool", "string", "double array"]
"""An option's type as a ROS parameter (the names ``config/planner.yaml`` states)."""

MessageForm = Literal["value", "default", "code", "trajectory"]
"""How ``rms_msgs/PlannerOptions`` carries an option (see :class:`OptionSpec`)."""

_ZERO: dict[ParameterType, Any] = {
    "double": 0.0,
    "integer": 0,
    "bool": False,
    "string": "",
    "double array": [],
}
_CAST: dict[ParameterType, Callable[[Any], Any]] = {
    "double": float,
    "integer": int,
    "bool": bool,
    "string": str,
    "double array": lambda value: tuple(float(v) for v in value),
}
_EXPECTED: dict[ParameterType, tuple[str, Callable[[Any], bool]]] = {
    "double": ("a number", lambda v: isinstance(v, int | float) and not isinstance(v, bool)),
    "integer": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "bool": ("true or false", lambda v: isinstance(v, bool)),
    "string": ("a string", lambda v: isinstance(v, str)),
}


@dataclass(frozen=True)
class OptionSpec:
    """The declaration of one option beyond its name, type and default.

    Attributes:
        doc: what the option means (also the node parameter's description).
        unit: its unit, "" for none.
        parameter: its type as the node parameter ``options.<name>`` and as the message
            field, or None for an option of the Python API only.
        message: how ``rms_msgs/PlannerOptions`` carries it (in the field of the same
            name): ``"value"`` as it is; ``"default"``: as it is, a zero / empty value
            meaning the node's default; ``"code"``: the enumeration's index in
            ``choices`` (the message's ``<NAME>_<CHOICE>`` constants); ``"trajectory"``:
            a JointTrajectory. None: not in the message (a request takes the node's).
        optional: None is a value; parameters and messages send it as 0 (any number <= 0
            reads as None), "" or [].
        choices: the values of an enumeration.
    """

    doc: str
    unit: str = ""
    parameter: ParameterType | None = None
    message: MessageForm | None = None
    optional: bool = False
    choices: tuple[str, ...] = ()

    def encode(self, value: Any) -> Any:
        """The option's value as a parameter / message value (None as the type's zero).

        Raises:
            ValueError: the option is not a parameter.
        """
        kind = self._kind()
        if value is None and self.optional:
            return list(_ZERO[kind]) if kind == "double array" else _ZERO[kind]
        return list(_CAST[kind](value)) if kind == "double array" else _CAST[kind](value)

    def decode(self, value: Any) -> Any:
        """The option's value from a parameter / message value of the right type.

        Raises:
            ValueError: the option is not a parameter.
        """
        kind = self._kind()
        if self.optional and (not float(value) > 0.0 if kind == "double" else not len(value)):
            return None
        return _CAST[kind](value)

    def read_parameter(self, name: str, value: Any) -> Any:
        """The option's value from the parameter ``options.<name>``, its type checked.

        Raises:
            OptionsError: naming ``options.<name>``: a value of the wrong type.
            ValueError: the option is not a parameter.
        """
        kind = self._kind()
        if kind == "double array":
            try:
                return None if value is None else self.decode(value)
            except (TypeError, ValueError):
                msg = f"{OPTION_PREFIX}{name}: not a list of numbers: {value!r}"
                raise OptionsError(msg) from None
        expected, accepts = _EXPECTED[kind]
        if not accepts(value):
            msg = f"{OPTION_PREFIX}{name}: expected {expected}, got {value!r}"
            raise OptionsError(msg)
        return self.decode(value)

    def _kind(self) -> ParameterType:
        if self.parameter is None:
            msg = "an option of the Python API only has no parameter / message value"
            raise ValueError(msg)
        return self.parameter


def _spec(doc: str, **spec: Any) -> dict[str, OptionSpec]:
    """The metadata of a field of PlannerOptions: its :class:`OptionSpec`."""
    return {"option": OptionSpec(doc, **spec)}


@dataclass(frozen=True)
class PlannerOptions:
    """Options of one offline planning run (mirrors ``rms_msgs/PlannerOptions``).

    ``PlannerOptions()`` is the preset ``"default"``, ``PRESETS["demo"]`` that of
    ``config/planner.yaml`` (:data:`PRESETS`). The attributes, generated from their
    declarations (:data:`OPTION_SPECS`), follow.
    """

    alpha: float = field(
        default=0.3,
        metadata=_spec(
            "magnitude weight of the specific force, in (0, 1) (thesis eq. 3.11-3.18); the "
            "start value when tune_alpha_beta",
            parameter="double",
            message="value",
        ),
    )
    beta: float = field(
        default=0.3,
        metadata=_spec(
            "magnitude weight of the angular velocity, in (0, 1); the start value when "
            "tune_alpha_beta",
            parameter="double",
            message="value",
        ),
    )
    gamma: float = field(
        default=0.8,
        metadata=_spec(
            "specific force (gamma) against angular velocity (1 - gamma) weight, in (0, 1); "
            "always fixed (the thesis settles on 0.2, section 5.5)",
            parameter="double",
            message="value",
        ),
    )
    tune_alpha_beta: bool = field(
        default=False,
        metadata=_spec(
            "make alpha, beta decision variables in [0.01, 1] with the extra cost "
            "(1/alpha - 1) + (1/beta - 1) (thesis eq. 5.3)",
            parameter="bool",
            message="value",
        ),
    )
    optimise_start: bool = field(
        default=False,
        metadata=_spec(
            "make the start configuration a decision variable within the joint limits "
            "(start_configuration is then the initial guess; thesis section 5.5)",
            parameter="bool",
            message="value",
        ),
    )
    start_configuration: tuple[float, ...] | None = field(
        default=None,
        metadata=_spec(
            "7 values in JOINT_NAMES order, joint_a1..joint_a6 (rad), joint_e1 (m), or None "
            "(parameter / message: empty) for the robot's start pose q_start of "
            "config/robot.yaml",
            unit="rad, m",
            parameter="double array",
            message="value",
            optional=True,
        ),
    )
    discretisation: Discretisation = field(
        default="full",
        metadata=_spec(
            '"full" (one acceleration per 12 ms sample) or "bspline" (a cubic B-spline per '
            'axis, thesis section 5.1.1; needs solver "ipopt" or "auto")',
            parameter="string",
            message="code",
            choices=DISCRETISATIONS,
        ),
    )
    bspline_knots: int = field(
        default=21,
        metadata=_spec(
            'k, the number of B-spline "Stützstellen" per axis, >= 1: the spline has k + 2 '
            "coefficients per axis, 7 (k + 2) variables (thesis section 5.1.1: 21, 43 ...)",
            parameter="integer",
            message="default",
        ),
    )
    bspline_refine: bool = field(
        default=False,
        metadata=_spec(
            "B-spline only: after solving with k knots, solve again with 2k + 1 warm-started "
            "from that optimum (thesis section 5.6)",
            parameter="bool",
            message="value",
        ),
    )
    solver: str = field(
        default="auto",
        metadata=_spec(
            '"auto" ("riccati" for the full discretisation where a C compiler is found, else '
            '"ipopt"), "riccati" (IPOPT\'s algorithm with the Newton step solved by a Riccati '
            "recursion, rms_planner.ocp.solvers.riccati.ipm; full only; overtaking 10 m/s, "
            'bounded jerk: about 1 s against IPOPT\'s 3.8 s, see bench), "ipopt" (the '
            'reference and the B-spline\'s solver) or "fatrop" (full only; its CasADi setup '
            "grows with N^2)",
            parameter="string",
            message="default",
            choices=SOLVERS,
        ),
    )
    max_iterations: int = field(
        default=500,
        metadata=_spec(
            "iteration limit of the solver per solve, >= 1",
            parameter="integer",
            message="default",
        ),
    )
    max_time_s: float | None = field(
        default=None,
        metadata=_spec(
            "wall-clock limit of a solve, or None (parameter / message: 0) for none; IPOPT "
            "(max_wall_time) and riccati honour it, FATROP has none, so it is refused with FATROP",
            unit="s",
            parameter="double",
            message="value",
            optional=True,
        ),
    )
    tolerance: float = field(
        default=1e-6,
        metadata=_spec(
            "convergence tolerance (optimality and constraint violation), in (0, 1)",
            parameter="double",
            message="default",
        ),
    )
    objective_scale: float = field(
        default=1.0,
        metadata=_spec(
            "the objective is multiplied by this inside the solver at the start (IPOPT's "
            "obj_scaling_factor; riccati likewise; not FATROP); optimality_gap rescales it "
            "further where the absolute tolerance met a small cost",
        ),
    )
    optimality_gap: float | None = field(
        default=None,
        metadata=_spec(
            "the certificate of convergence: at the solution the barrier's share of the "
            "objective, sum z_i s_i / |f| (the duality gap of the barrier problem relative to "
            "the cost), must be at most this; where it is larger the absolute tolerances met "
            "a small cost, and the objective is rescaled by the shortfall and the solve goes "
            "on (riccati: an exact change of units of the multipliers and mu; IPOPT: a warm "
            "restart with obj_scaling_factor). None: the default, "
            "ocp.outcome.DEFAULT_OPTIMALITY_GAP = 0 (the absolute tests only; 1 reaches the "
            "optimum of overtaking 12 s in 165 iterations instead of 35); refused above 0 "
            "with FATROP (no objective scaling)",
        ),
    )
    inertia_scaling: InertiaScaling = field(
        default="identity",
        metadata=_spec(
            'riccati\'s inertia correction: "identity" (IPOPT\'s delta_w I) or "curvature" '
            "(delta_w diag(d): d the median curvature of each stage variable in the "
            "objective at the start, at least 1e-3 of the largest, mean 1; so the jerks, "
            "which the thesis cost does not see, are hardly regularised: the braking of "
            "bench --case hard in 244 iterations instead of 615, the country road in 309 "
            "instead of 400 at a 10 % lower cost; clean references take up to 21 more); refused "
            "with IPOPT and FATROP",
            choices=INERTIA_SCALINGS,
        ),
    )
    warm_start: WarmStart = field(
        default="zero",
        metadata=_spec(
            'initial guess: "zero" (standing still at the start pose), "online" (the online '
            'planner\'s washout solution) or "supplied" (warm_start_trajectory; a request only)',
            parameter="string",
            message="code",
            choices=WARM_STARTS,
        ),
    )
    warm_start_trajectory: Trajectory | None = field(
        default=None,
        metadata=_spec(
            '(q, qd, qdd), each (N, 7) at the reference\'s samples, for warm_start "supplied"',
            message="trajectory",
        ),
    )
    warm_start_provider: WarmStartProvider | None = field(
        default=None,
        metadata=_spec(
            'overrides the online planner for warm_start "online": a callable '
            "(reference, robot) -> (q, qd, qdd); None imports rms_planner.online.plan_online",
        ),
    )
    cost: CostFunction = field(
        default="thesis",
        metadata=_spec(
            'what is minimised: "thesis" (eq. 3.18; the direction terms use the lifted cosine, '
            'so a perfect simulator scores 0) or "vestibular" (the perceived error of each head '
            "axis over its perception threshold, through the canal and otolith models of "
            "perception_set; alpha, beta do not enter it, so it needs tune_alpha_beta false)",
            parameter="string",
            message="default",
            choices=COST_FUNCTIONS,
        ),
    )
    rate_bound: RateBound = field(
        default="thesis",
        metadata=_spec(
            'the rate bound on T_lower: "thesis" (|omega_P| <= 3 deg/s) or "perception" (per '
            "head axis, |omega_P,i| <= that axis' threshold in perception_set)",
            parameter="string",
            message="default",
            choices=RATE_BOUNDS,
        ),
    )
    perception_set: str | None = field(
        default=None,
        metadata=_spec(
            "vestibular parameter set of config/perception.yaml, or None (parameter / message: "
            '"") for its default; used by the vestibular cost, the per-axis rate bound and the '
            "perception metrics every plan reports",
            parameter="string",
            message="default",
            optional=True,
        ),
    )
    delay_window_s: float = field(
        default=1.0,
        metadata=_spec(
            "the largest simulator delay the perception metrics search, > 0; the reference "
            "must be longer",
            unit="s",
            parameter="double",
            message="default",
        ),
    )
    jerk_limit: bool = field(
        default=True,
        metadata=_spec(
            "plan with bounded jerk: the acceleration is a state, linear between samples, the "
            "jerk within qddd_max of config/limits.yaml, start and end at rest with zero "
            "acceleration. False plans the thesis's held accelerations (steps at every sample; "
            "for comparison: reported with jerk violations and not played)",
            parameter="bool",
            message="value",
        ),
    )

    planning: Planning = field(
        default="full",
        metadata=_spec(
            '"full" (one problem over the whole ride) or "receding" (window by window: each '
            "window of receding_window_s the same problem from the previous window's committed "
            "state, ending at rest; receding_step_s of it committed; memory bounded by the "
            'window; needs discretisation "full", solver "riccati" or "auto", jerk_limit, '
            'fixed alpha, beta and start pose, warm_start "zero")',
            parameter="string",
            choices=PLANNINGS,
        ),
    )
    receding_window_s: float = field(
        default=60.0,
        metadata=_spec(
            'planning "receding": the window, at least the time to stop from full acceleration '
            "within the limits ((1 + sqrt 2) qdd_max / qddd_max, 0.48 s)",
            unit="s",
            parameter="double",
        ),
    )
    receding_step_s: float = field(
        default=30.0,
        metadata=_spec(
            'planning "receding": the part of each window committed before the next window is '
            "planned from its end, one sample (12 ms) up to receding_window_s",
            unit="s",
            parameter="double",
        ),
    )

    @classmethod
    def from_parameters(cls, values: Mapping[str, Any]) -> PlannerOptions:
        """Options from node-parameter values (not yet validated against a robot).

        Args:
            values: option name (the parameter ``options.<name>`` without the prefix, as
                in ``config/planner.yaml``) to value; missing options take
                ``PlannerOptions()``'s.

        Raises:
            OptionsError: naming ``options.<name>``: an unknown name, a value of the wrong
                type, or warm_start "supplied" (only a request can supply a trajectory).
        """
        unknown = sorted(set(values) - set(PARAMETER_SPECS))
        if unknown:
            msg = (
                f"{OPTION_PREFIX}{unknown[0]}: unknown planner option "
                f"(known: {', '.join(PARAMETER_SPECS)})"
            )
            raise OptionsError(msg)
        defaults = cls().to_parameters()
        changes = {
            name: spec.read_parameter(name, values[name] if name in values else defaults[name])
            for name, spec in PARAMETER_SPECS.items()
        }
        if changes["warm_start"] == "supplied":
            msg = (
                f"{OPTION_PREFIX}warm_start: 'supplied' needs a trajectory; only a request "
                "can supply one"
            )
            raise OptionsError(msg)
        return cls(**changes)

    def to_parameters(self) -> dict[str, Any]:
        """The options as node-parameter values (:meth:`from_parameters`' input).

        Returns:
            Option name (without ``options.``) to value, in declaration order: None as 0,
            "" or [], tuples as lists; the options of the Python API only are left out.
        """
        return {name: spec.encode(getattr(self, name)) for name, spec in PARAMETER_SPECS.items()}


OPTION_SPECS: Mapping[str, OptionSpec] = MappingProxyType(
    {f.name: f.metadata["option"] for f in fields(PlannerOptions)}
)
"""Every option's declaration, in the field order of :class:`PlannerOptions`."""

PARAMETER_SPECS: Mapping[str, OptionSpec] = MappingProxyType(
    {name: spec for name, spec in OPTION_SPECS.items() if spec.parameter is not None}
)
"""The options that are node parameters (``options.<name>``), in declaration order."""

PRESETS: Mapping[str, PlannerOptions] = MappingProxyType(
    {
        "default": PlannerOptions(),
        "demo": PlannerOptions(
            alpha=0.9, beta=0.9, gamma=0.2, tune_alpha_beta=True, optimise_start=True
        ),
    }
)
"""Named option sets: ``"default"`` is ``PlannerOptions()`` (the thesis cost, weights
fixed at alpha = beta = 0.3, gamma = 0.8, start pose fixed), ``"demo"`` the values of
``config/planner.yaml`` that ``make demo`` plans with (alpha, beta tuned from 0.9,
gamma = 0.2, start pose optimised; the thesis's tuned run, section 5.5)."""


def _attributes_doc() -> str:
    lines = ["", "    Attributes:"]
    for name, spec in OPTION_SPECS.items():
        unit = f" [{spec.unit}]" if spec.unit else ""
        text = f"{name}{unit}: {spec.doc}."
        lines.append(textwrap.fill(text, 88, initial_indent=" " * 8, subsequent_indent=" " * 12))
    return "\n".join(lines) + "\n"


PlannerOptions.__doc__ = (PlannerOptions.__doc__ or "") + _attributes_doc()


def resolved_solver(options: PlannerOptions) -> str:
    """The solver a plan runs: ``options.solver``, with ``auto`` resolved.

    ``auto`` is ``riccati`` for the full discretisation when a C compiler is on PATH
    (its recursion is compiled on first use), else ``ipopt``; a plan reports the solver
    that ran (``PlanResult.solver``).
    """
    if options.solver != "auto":
        return str(options.solver)
    return "riccati" if options.discretisation == "full" and c_compiler() else "ipopt"


__all__ = [
    "COST_FUNCTIONS",
    "DISCRETISATIONS",
    "INERTIA_SCALINGS",
    "OPTION_PREFIX",
    "OPTION_SPECS",
    "PARAMETER_SPECS",
    "PLANNINGS",
    "PRESETS",
    "RATE_BOUNDS",
    "SOLVERS",
    "STAGE_SOLVERS",
    "WARM_STARTS",
    "CostFunction",
    "Discretisation",
    "MessageForm",
    "OptionSpec",
    "ParameterType",
    "PlannerOptions",
    "Planning",
    "RateBound",
    "WarmStart",
    "WarmStartProvider",
    "resolved_solver",
]
