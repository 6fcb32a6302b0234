"""Rigid-body kinematics shared by the manoeuvre models: from a body motion to IMU signals.

A model (vehicle, aircraft) describes the motion of its body on a fine, uniform time grid
as a :class:`BodyMotion`: the acceleration of a body-fixed origin O in the world frame
(x, y horizontal, z up, gravity along -z) and the body attitude as Z-Y-X Euler angles
(yaw psi, pitch theta, roll phi; ``R_world_body = Rz(psi) @ Ry(theta) @ Rx(phi)``) with
their first and second time derivatives. Body axes follow REP 103 (x forward, y left,
z up), so positive pitch is nose down and positive roll lifts the left side.

:func:`imu_at` then gives exactly what an ideal IMU fixed at a body point with body-aligned
axes measures: the specific force ``f = R^T (a_point + g e_z)`` (+9.81 m/s^2 along z at rest
upright) and the angular velocity ``R^T omega``, both in body axes. The kinematics are exact
for the given Euler-angle trajectories (no small-angle approximation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

GRAVITY_MPS2 = 9.81
"""Gravitational acceleration used by the models (the value the SPEC uses), m/s^2."""


@dataclass(frozen=True)
class BodyMotion:
    """The motion of a rigid body sampled on a uniform fine grid.

    Attributes:
        t_s: (M,) sample times, s, uniform.
        accel_origin_world: (M, 3) acceleration of the body origin O in the world frame,
            m/s^2 (without gravity).
        euler_zyx: (M, 3) yaw, pitch, roll (psi, theta, phi), rad.
        euler_zyx_rate: (M, 3) their first time derivatives, rad/s.
        euler_zyx_accel: (M, 3) their second time derivatives, rad/s^2.
        head_position_body: (3,) position of the occupant's head relative to O in body
            axes, m.
    """

    t_s: NDArray[np.float64]
    accel_origin_world: NDArray[np.float64]
    euler_zyx: NDArray[np.float64]
    euler_zyx_rate: NDArray[np.float64]
    euler_zyx_accel: NDArray[np.float64]
    head_position_body: NDArray[np.float64]


def rotation_zyx(euler_zyx: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return ``R_world_body = Rz(psi) Ry(theta) Rx(phi)`` for (M, 3) Euler angles.

    Args:
        euler_zyx: (M, 3) yaw, pitch, roll in rad.

    Returns:
        (M, 3, 3) rotation matrices.
    """
    psi, theta, phi = euler_zyx[:, 0], euler_zyx[:, 1], euler_zyx[:, 2]
    cps, sps = np.cos(psi), np.sin(psi)
    cth, sth = np.cos(theta), np.sin(theta)
    cph, sph = np.cos(phi), np.sin(phi)
    rot = np.empty((euler_zyx.shape[0], 3, 3))
    rot[:, 0, 0] = cps * cth
    rot[:, 0, 1] = cps * sth * sph - sps * cph
    rot[:, 0, 2] = cps * sth * cph + sps * sph
    rot[:, 1, 0] = sps * cth
    rot[:, 1, 1] = sps * sth * sph + cps * cph
    rot[:, 1, 2] = sps * sth * cph - cps * sph
    rot[:, 2, 0] = -sth
    rot[:, 2, 1] = cth * sph
    rot[:, 2, 2] = cth * cph
    return rot


def angular_velocity_world(
    motion: BodyMotion,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return the body's angular velocity and angular acceleration in world axes.

    With ``a2 = Rz(psi) e_y`` and ``a3 = Rz(psi) Ry(theta) e_x`` (the pitch and roll axes),
    ``omega = psi' e_z + theta' a2 + phi' a3`` and its exact time derivative.

    Args:
        motion: the body motion.

    Returns:
        (omega_world, omega_dot_world), each (M, 3), rad/s and rad/s^2.
    """
    psi, theta = motion.euler_zyx[:, 0], motion.euler_zyx[:, 1]
    dpsi, dtheta, dphi = (motion.euler_zyx_rate[:, i] for i in range(3))
    ddpsi, ddtheta, ddphi = (motion.euler_zyx_accel[:, i] for i in range(3))
    m = psi.shape[0]
    e_z = np.tile([0.0, 0.0, 1.0], (m, 1))
    a2 = np.stack([-np.sin(psi), np.cos(psi), np.zeros(m)], axis=1)
    a3 = np.stack(
        [np.cos(psi) * np.cos(theta), np.sin(psi) * np.cos(theta), -np.sin(theta)], axis=1
    )
    omega = dpsi[:, None] * e_z + dtheta[:, None] * a2 + dphi[:, None] * a3
    a2_dot = np.cross(dpsi[:, None] * e_z, a2)
    a3_dot = np.cross(dpsi[:, None] * e_z + dtheta[:, None] * a2, a3)
    omega_dot = (
        ddpsi[:, None] * e_z
        + ddtheta[:, None] * a2
        + ddphi[:, None] * a3
        + dtheta[:, None] * a2_dot
        + dphi[:, None] * a3_dot
    )
    return omega, omega_dot


def imu_at(
    motion: BodyMotion,
    point_body: NDArray[np.float64] | None = None,
    *,
    every: int = 1,
    gravity_mps2: float = GRAVITY_MPS2,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Ideal IMU signals at a body point, body axes, on every ``every``-th fine sample.

    Args:
        motion: the body motion.
        point_body: (3,) position of the IMU relative to the body origin in body axes, m;
            None means the head (``motion.head_position_body``).
        every: decimation factor on the fine grid (12 for 12 ms from a 1 ms grid).
        gravity_mps2: gravitational acceleration, m/s^2.

    Returns:
        (t_s, specific_force_body, angular_velocity_body): (K,), (K, 3) m/s^2, (K, 3) rad/s.
    """
    point = motion.head_position_body if point_body is None else np.asarray(point_body)
    sl = slice(None, None, every)
    sub = BodyMotion(
        t_s=motion.t_s[sl],
        accel_origin_world=motion.accel_origin_world[sl],
        euler_zyx=motion.euler_zyx[sl],
        euler_zyx_rate=motion.euler_zyx_rate[sl],
        euler_zyx_accel=motion.euler_zyx_accel[sl],
        head_position_body=motion.head_position_body,
    )
    rot = rotation_zyx(sub.euler_zyx)
    omega, omega_dot = angular_velocity_world(sub)
    r_world = rot @ np.asarray(point, dtype=np.float64)
    accel_point = (
        sub.accel_origin_world
        + np.cross(omega_dot, r_world)
        + np.cross(omega, np.cross(omega, r_world))
    )
    accel_point[:, 2] += gravity_mps2
    rot_t = np.transpose(rot, (0, 2, 1))
    specific_force = np.einsum("kij,kj->ki", rot_t, accel_point)
    angular_velocity = np.einsum("kij,kj->ki", rot_t, omega)
    return sub.t_s.copy(), specific_force, angular_velocity


def smoothstep7(xi: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """C3-continuous step from 0 to 1 on [0, 1] (clamped outside), the septic polynomial.

    ``s = 35 xi^4 - 84 xi^5 + 70 xi^6 - 20 xi^7``: value, slope, curvature and jerk are
    continuous at both ends, so a path or schedule built from it has continuous
    curvature rate (steering rate, jerk).

    Args:
        xi: normalised coordinate(s).

    Returns:
        s(xi) as an array.
    """
    x = np.clip(np.asarray(xi, dtype=np.float64), 0.0, 1.0)
    return x**4 * (35.0 + x * (-84.0 + x * (70.0 - 20.0 * x)))


def smoothstep7_derivatives(
    xi: NDArray[np.float64] | float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Value and first three derivatives (w.r.t. xi) of :func:`smoothstep7`, clamped.

    Args:
        xi: normalised coordinate(s).

    Returns:
        (s, s', s'', s''') with zero derivatives outside [0, 1].
    """
    x = np.asarray(xi, dtype=np.float64)
    inside = (x > 0.0) & (x < 1.0)
    xc = np.clip(x, 0.0, 1.0)
    s = smoothstep7(xc)
    d1 = np.where(inside, 140.0 * xc**3 * (1.0 - xc) ** 3, 0.0)
    d2 = np.where(inside, 420.0 * xc**2 * (1.0 - xc) ** 2 * (1.0 - 2.0 * xc), 0.0)
    d3 = np.where(inside, 840.0 * xc * (1.0 - xc) * (1.0 - 5.0 * xc + 5.0 * xc**2), 0.0)
    return s, d1, d2, d3


__all__ = [
    "GRAVITY_MPS2",
    "BodyMotion",
    "angular_velocity_world",
    "imu_at",
    "rotation_zyx",
    "smoothstep7",
    "smoothstep7_derivatives",
]
