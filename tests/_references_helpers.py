"""Helpers for the references tests: write IMU bags with the real rosbags writer."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

STORE = get_typestore(Stores.ROS2_JAZZY)
IMU = "sensor_msgs/msg/Imu"


def imu_message(
    stamp_ns: int,
    f: Sequence[float],
    w: Sequence[float],
    *,
    frame_id: str = "imu_link",
    accel_cov0: float = 0.0,
    gyro_cov0: float = 0.0,
) -> object:
    """A sensor_msgs/Imu message (rosbags Jazzy types)."""
    t = STORE.types
    accel_cov = np.zeros(9)
    accel_cov[0] = accel_cov0
    gyro_cov = np.zeros(9)
    gyro_cov[0] = gyro_cov0
    orientation_cov = np.zeros(9)
    orientation_cov[0] = -1.0
    return t[IMU](
        header=t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](
                sec=int(stamp_ns) // 1_000_000_000, nanosec=int(stamp_ns) % 1_000_000_000
            ),
            frame_id=frame_id,
        ),
        orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        orientation_covariance=orientation_cov,
        angular_velocity=t["geometry_msgs/msg/Vector3"](
            x=float(w[0]), y=float(w[1]), z=float(w[2])
        ),
        angular_velocity_covariance=gyro_cov,
        linear_acceleration=t["geometry_msgs/msg/Vector3"](
            x=float(f[0]), y=float(f[1]), z=float(f[2])
        ),
        linear_acceleration_covariance=accel_cov,
    )


def write_imu_bag(
    path: Path,
    stamps_ns: NDArray[np.int64] | Sequence[int],
    f: NDArray[np.float64],
    w: NDArray[np.float64],
    *,
    topic: str = "/imu/data",
    storage: StoragePlugin = StoragePlugin.MCAP,
    log_times_ns: Sequence[int] | None = None,
    header_stamps_ns: Sequence[int] | None = None,
    extra_imu_topics: Sequence[str] = (),
    extra_string_topics: Sequence[str] = (),
    accel_cov0: Sequence[float] | None = None,
) -> Path:
    """Write an IMU bag; log times default to the stamps, header stamps too."""
    stamps = [int(s) for s in stamps_ns]
    logs = [int(s) for s in log_times_ns] if log_times_ns is not None else stamps
    headers = [int(s) for s in header_stamps_ns] if header_stamps_ns is not None else stamps
    with Writer(path, version=9, storage_plugin=storage) as writer:
        conn = writer.add_connection(topic, IMU, typestore=STORE)
        extra = [writer.add_connection(t, IMU, typestore=STORE) for t in extra_imu_topics]
        strings = [
            writer.add_connection(t, "std_msgs/msg/String", typestore=STORE)
            for t in extra_string_topics
        ]
        for i, (log, head) in enumerate(zip(logs, headers, strict=True)):
            cov0 = 0.0 if accel_cov0 is None else accel_cov0[i]
            raw = STORE.serialize_cdr(imu_message(head, f[i], w[i], accel_cov0=cov0), IMU)
            writer.write(conn, log, raw)
            for c in extra:
                writer.write(c, log, raw)
            for c in strings:
                msg = STORE.types["std_msgs/msg/String"](data="x")
                writer.write(c, log, STORE.serialize_cdr(msg, "std_msgs/msg/String"))
    return path


def rest_samples(n: int, period_ns: int = 12_000_000, t0_ns: int = 1_700_000_000_000_000_000):
    """n samples of an IMU at rest (f = +9.81 z), with stamps."""
    stamps = t0_ns + np.arange(n, dtype=np.int64) * period_ns
    f = np.tile([0.0, 0.0, 9.81], (n, 1))
    w = np.zeros((n, 3))
    return stamps, f, w
