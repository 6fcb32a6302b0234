"""The perception cost of the thesis (eq. 3.11-3.18, 5.3), evaluated in numpy.

This module is the independent evaluation of a trajectory: it takes sampled specific
forces and angular velocities (reference and perceived) and returns the cost and its
terms. The optimiser (:mod:`rms_planner.ocp`) builds the same formula symbolically in
CasADi; the two share only the constants below, never a code path, so a test can compare
the solver's objective with this evaluation of the independently computed perceived
motion.

Definitions (per sample k, dt the sample period; all vectors in the head frame):

* ``a_abs = |f_ref - f_P| * alpha * gamma``
* ``a_dir = (1 - f_ref^ . f_P^) * gamma``
* ``w_abs = |w_ref - w_P| * beta * (1 - gamma)``, counted only on T_higher
* ``w_dir = (1 - w_ref^ . w_P^) * (1 - gamma)``
* ``L = sum_k dt * (a_abs^2 + a_dir^2 + w_dir^2) + sum_{k in T_higher} dt * w_abs^2``
* with tuning: ``+ (1/alpha - 1) + (1/beta - 1)`` (eq. 5.3)

The specific force is used in the IMU convention ``f = -a_P``; every term is unchanged when
both the reference and the perceived vector flip sign, so this equals the thesis's cost in
``a``. The unit vectors use the smooth norm ``v / sqrt(v . v + eps^2)`` (eps below), so a
vanishing vector has a zero unit vector and no NaN; the magnitude terms are squared norms
and need no smoothing. The sum is the rectangle rule of the integral at the 12 ms samples
(all N samples, t_0 .. t_E).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rms_planner.errors import OptionsError

SPECIFIC_FORCE_EPS_M_S2 = 1e-2
"""Smoothing of the specific-force norm in the direction term, m/s^2 (|f| is ~9.81)."""

ANGULAR_VELOCITY_EPS_RAD_S = 3e-3
"""Smoothing of the angular-velocity norm in the direction term, rad/s.

0.17 deg/s, about 1/17 of the perception threshold: the direction of a rate far below
what can be perceived carries no meaning, and a smaller value makes the direction term
nearly discontinuous at zero rate. The value sets a floor under the rate-direction term
wherever the reference rate is near zero, so it trades cost fidelity against solver
effort. Measured on overtaking_10mps, full resolution, IPOPT from standstill at the
default start pose, idle machine (offline optimum, IPOPT iterations, solve time; online
planner's cost): 5e-3: 0.0272, 43 it, 2.7 s, online 0.491; 3e-3: 0.0162, 63 it, 4.0 s,
online 0.494; 2e-3: 0.0100, 82 it, 5.4 s, online 0.494; 1e-3: 0.0038, 104 it (from the
online start pose)."""

OMEGA_THRESHOLD_RAD_S = 0.05236
"""Perception threshold of angular rates (thesis eq. 3.1, 3 deg/s)."""


@dataclass(frozen=True)
class CostTerms:
    """The cost of one trajectory and its terms (dimensionless, s * weighted error^2).

    Attributes:
        a_abs: sum of dt * a_abs^2 (specific-force magnitude error).
        a_dir: sum of dt * a_dir^2 (specific-force direction error).
        w_abs: sum of dt * w_abs^2 over T_higher (angular-velocity magnitude error).
        w_dir: sum of dt * w_dir^2 (angular-velocity direction error).
        tuning: (1/alpha - 1) + (1/beta - 1) when alpha, beta are tuned, else 0.
    """

    a_abs: float
    a_dir: float
    w_abs: float
    w_dir: float
    tuning: float = 0.0

    @property
    def total(self) -> float:
        """The total cost, the sum of all terms."""
        return self.a_abs + self.a_dir + self.w_abs + self.w_dir + self.tuning

    def as_dict(self) -> dict[str, float]:
        """The terms as a dict (keys a_abs, a_dir, w_abs, w_dir, tuning, total)."""
        out = asdict(self)
        out["total"] = self.total
        return out


def _samples(name: str, value: ArrayLike, n: int | None) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3:
        msg = f"{name}: expected shape (N, 3), got {arr.shape}"
        raise OptionsError(msg)
    if n is not None and arr.shape[0] != n:
        msg = f"{name}: expected {n} samples, got {arr.shape[0]}"
        raise OptionsError(msg)
    if not np.isfinite(arr).all():
        i = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        msg = f"{name}: non-finite value at sample {i}"
        raise OptionsError(msg)
    return arr


def _check_weight(name: str, value: float) -> float:
    v = float(value)
    if not 0.0 < v <= 1.0:
        msg = f"{name}: weight must be in (0, 1], got {v}"
        raise OptionsError(msg)
    return v


def _unit(v: NDArray[np.float64], eps: float) -> NDArray[np.float64]:
    return v / np.sqrt(np.sum(v * v, axis=1, keepdims=True) + eps * eps)[:, :]


def higher_mask(reference_w_filtered: ArrayLike) -> NDArray[np.bool_]:
    """T_higher: samples where the (filtered) reference rate exceeds the threshold.

    Args:
        reference_w_filtered: (N, 3) high-pass filtered reference angular velocity, rad/s.

    Returns:
        (N,) boolean mask, True on T_higher (thesis eq. 3.11), False on T_lower.
    """
    w = np.asarray(reference_w_filtered, dtype=np.float64)
    return np.linalg.norm(w, axis=1) > OMEGA_THRESHOLD_RAD_S


def cost_samples(  # noqa: PLR0917 (the API of the spec: arrays, then weights)
    reference_f: ArrayLike,
    reference_w_filtered: ArrayLike,
    perceived_f: ArrayLike,
    perceived_w: ArrayLike,
    alpha: float,
    beta: float,
    gamma: float,
) -> dict[str, NDArray[np.float64]]:
    """Per-sample squared terms a_abs^2, a_dir^2, w_abs^2 (masked to T_higher), w_dir^2.

    Args:
        reference_f: (N, 3) reference specific force, m/s^2 (IMU convention).
        reference_w_filtered: (N, 3) high-pass filtered reference angular velocity, rad/s.
        perceived_f: (N, 3) perceived specific force, m/s^2 (IMU convention).
        perceived_w: (N, 3) perceived angular velocity, rad/s.
        alpha: magnitude weight of the specific force, (0, 1].
        beta: magnitude weight of the angular velocity, (0, 1].
        gamma: specific force vs angular velocity weight, (0, 1).

    Returns:
        Dict of (N,) arrays with keys a_abs, a_dir, w_abs, w_dir (already squared).

    Raises:
        OptionsError: on bad shapes, non-finite samples or weights out of range.
    """
    f_ref = _samples("reference_f", reference_f, None)
    n = f_ref.shape[0]
    w_ref = _samples("reference_w_filtered", reference_w_filtered, n)
    f_p = _samples("perceived_f", perceived_f, n)
    w_p = _samples("perceived_w", perceived_w, n)
    alpha = _check_weight("alpha", alpha)
    beta = _check_weight("beta", beta)
    gamma = float(gamma)
    if not 0.0 < gamma < 1.0:
        msg = f"gamma: weight must be in (0, 1), got {gamma}"
        raise OptionsError(msg)
    df = f_ref - f_p
    dw = w_ref - w_p
    a_abs = np.sum(df * df, axis=1) * (alpha * gamma) ** 2
    cos_f = np.sum(
        _unit(f_ref, SPECIFIC_FORCE_EPS_M_S2) * _unit(f_p, SPECIFIC_FORCE_EPS_M_S2), axis=1
    )
    a_dir = ((1.0 - cos_f) * gamma) ** 2
    mask = higher_mask(w_ref)
    w_abs = np.where(mask, np.sum(dw * dw, axis=1) * (beta * (1.0 - gamma)) ** 2, 0.0)
    cos_w = np.sum(
        _unit(w_ref, ANGULAR_VELOCITY_EPS_RAD_S) * _unit(w_p, ANGULAR_VELOCITY_EPS_RAD_S),
        axis=1,
    )
    w_dir = ((1.0 - cos_w) * (1.0 - gamma)) ** 2
    return {"a_abs": a_abs, "a_dir": a_dir, "w_abs": w_abs, "w_dir": w_dir}


def evaluate_cost(  # noqa: PLR0917 (the API of the spec: arrays, dt, weights)
    reference_f: ArrayLike,
    reference_w_filtered: ArrayLike,
    perceived_f: ArrayLike,
    perceived_w: ArrayLike,
    dt_s: float,
    alpha: float,
    beta: float,
    gamma: float,
    *,
    tuning: bool = False,
) -> CostTerms:
    """Evaluate the thesis's cost (eq. 3.18, with eq. 5.3 when ``tuning``).

    Args:
        reference_f: (N, 3) reference specific force, m/s^2 (IMU convention).
        reference_w_filtered: (N, 3) high-pass filtered reference angular velocity
            (see :func:`rms_planner.preprocess.highpass_angular_velocity`), rad/s.
        perceived_f: (N, 3) perceived specific force, m/s^2 (IMU convention).
        perceived_w: (N, 3) perceived angular velocity, rad/s.
        dt_s: sample period, s.
        alpha: magnitude weight of the specific force, (0, 1].
        beta: magnitude weight of the angular velocity, (0, 1].
        gamma: specific force vs angular velocity weight, (0, 1).
        tuning: add (1/alpha - 1) + (1/beta - 1) (alpha, beta were decision variables).

    Returns:
        The cost terms; ``.total`` is the cost.

    Raises:
        OptionsError: on bad shapes, non-finite samples, weights or period out of range.
    """
    dt = float(dt_s)
    if not np.isfinite(dt) or dt <= 0.0:
        msg = f"dt_s: sample period must be positive, got {dt_s!r}"
        raise OptionsError(msg)
    terms = cost_samples(
        reference_f, reference_w_filtered, perceived_f, perceived_w, alpha, beta, gamma
    )
    extra = (1.0 / alpha - 1.0) + (1.0 / beta - 1.0) if tuning else 0.0
    return CostTerms(
        a_abs=float(dt * terms["a_abs"].sum()),
        a_dir=float(dt * terms["a_dir"].sum()),
        w_abs=float(dt * terms["w_abs"].sum()),
        w_dir=float(dt * terms["w_dir"].sum()),
        tuning=float(extra),
    )


def standstill(  # noqa: PLR0917 (mirrors evaluate_cost)
    reference_f: ArrayLike,
    reference_w_filtered: ArrayLike,
    rest_specific_force: ArrayLike,
    dt_s: float,
    alpha: float,
    beta: float,
    gamma: float,
) -> CostTerms:
    """The cost of not moving: the occupant feels ``rest_specific_force`` and no rotation.

    Args:
        reference_f: (N, 3) reference specific force, m/s^2.
        reference_w_filtered: (N, 3) filtered reference angular velocity, rad/s.
        rest_specific_force: (3,) specific force felt at rest in the start pose
            (+9.81 along z when the head is upright), m/s^2.
        dt_s: sample period, s.
        alpha: magnitude weight of the specific force.
        beta: magnitude weight of the angular velocity.
        gamma: specific force vs angular velocity weight.

    Returns:
        The cost terms of the standstill trajectory (no tuning term).
    """
    f_ref = np.asarray(reference_f, dtype=np.float64)
    rest = np.broadcast_to(np.asarray(rest_specific_force, dtype=np.float64), f_ref.shape)
    return evaluate_cost(
        f_ref,
        reference_w_filtered,
        rest,
        np.zeros_like(f_ref),
        dt_s,
        alpha,
        beta,
        gamma,
    )


__all__ = [
    "ANGULAR_VELOCITY_EPS_RAD_S",
    "OMEGA_THRESHOLD_RAD_S",
    "SPECIFIC_FORCE_EPS_M_S2",
    "CostTerms",
    "cost_samples",
    "evaluate_cost",
    "higher_mask",
    "standstill",
]
