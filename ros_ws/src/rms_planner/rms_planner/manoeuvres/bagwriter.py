"""Writing the manoeuvre bags and comparing bag contents (for the regeneration check).

The bags are written by :func:`rms_planner.reference_io.write_reference_bag` (rosbags'
writer, MCAP storage, log time = header stamp), so their content depends only on the
reference. :func:`bag_content` reads a bag back message by message, independently of
:func:`rms_planner.reference_io.read_reference` (no resampling, no validation), and
:func:`compare_bag_content` lists the differences between two bags.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from numpy.typing import NDArray

from rms_planner.errors import ReferenceOutputError
from rms_planner.reference import MotionReference
from rms_planner.reference_io import (
    DEFAULT_TOPIC,
    IMU_MSGTYPE,
    ImuCovariance,
    _typestore,
    write_reference_bag,
)


@dataclass(frozen=True)
class BagContent:
    """The messages of one topic of a bag, as arrays.

    Attributes:
        topic: the topic.
        msgtype: its message type.
        log_time_ns: (N,) log times.
        stamp_ns: (N,) header stamps.
        frame_ids: header frame ids.
        values: (N, 10) orientation (x, y, z, w), angular velocity, linear acceleration.
        covariances: (N, 27) orientation, angular velocity, linear acceleration covariances.
        custom_data: the bag's metadata custom_data.
    """

    topic: str
    msgtype: str
    log_time_ns: NDArray[np.int64]
    stamp_ns: NDArray[np.int64]
    frame_ids: tuple[str, ...]
    values: NDArray[np.float64]
    covariances: NDArray[np.float64]
    custom_data: dict[str, str]


def bag_content(path: str | Path, *, topic: str = DEFAULT_TOPIC) -> BagContent:
    """Read every ``sensor_msgs/Imu`` message of ``topic`` from a bag.

    Args:
        path: the bag directory.
        topic: the topic.

    Returns:
        The content.
    """
    from rosbags.rosbag2 import Reader  # noqa: PLC0415

    store = _typestore()
    logs, stamps, frames, values, covs = [], [], [], [], []
    with Reader(Path(path)) as reader:
        connections = [c for c in reader.connections if c.topic == topic]
        msgtype = connections[0].msgtype if connections else ""
        for _, log_time, raw in reader.messages(connections):
            m = store.deserialize_cdr(raw, IMU_MSGTYPE)
            logs.append(log_time)
            stamps.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)
            frames.append(m.header.frame_id)
            o, w, a = m.orientation, m.angular_velocity, m.linear_acceleration
            values.append((o.x, o.y, o.z, o.w, w.x, w.y, w.z, a.x, a.y, a.z))
            covs.append(
                np.concatenate(
                    [
                        m.orientation_covariance,
                        m.angular_velocity_covariance,
                        m.linear_acceleration_covariance,
                    ]
                )
            )
    meta_file = Path(path) / "metadata.yaml"
    meta = yaml.safe_load(meta_file.read_text(encoding="utf-8")) if meta_file.is_file() else {}
    info = (meta or {}).get("rosbag2_bagfile_information", {})
    custom = {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
    return BagContent(
        topic=topic,
        msgtype=msgtype,
        log_time_ns=np.array(logs, dtype=np.int64),
        stamp_ns=np.array(stamps, dtype=np.int64),
        frame_ids=tuple(frames),
        values=np.array(values, dtype=np.float64).reshape(-1, 10),
        covariances=np.array(covs, dtype=np.float64).reshape(-1, 27),
        custom_data=custom,
    )


def compare_bag_content(
    a: BagContent, b: BagContent, *, rtol: float = 1e-9, atol: float = 1e-9
) -> list[str]:
    """List the differences between two bags' messages (empty: equal).

    Stamps, log times, frame ids, message type, covariances and custom data must be
    identical; the values may differ by ``atol + rtol * |value|`` (floating-point
    differences between machines; on one machine the regeneration is bit-identical).

    Args:
        a: first bag.
        b: second bag.
        rtol: relative tolerance on values.
        atol: absolute tolerance on values.

    Returns:
        Human-readable differences, the first message index named.
    """
    out: list[str] = []
    if a.msgtype != b.msgtype:
        out.append(f"message type {a.msgtype!r} != {b.msgtype!r}")
    if a.stamp_ns.shape != b.stamp_ns.shape:
        out.append(f"message count {a.stamp_ns.size} != {b.stamp_ns.size}")
        return out
    for label, x, y in (
        ("header stamp", a.stamp_ns, b.stamp_ns),
        ("log time", a.log_time_ns, b.log_time_ns),
    ):
        bad = np.flatnonzero(x != y)
        if bad.size:
            i = int(bad[0])
            out.append(f"{label} differs at message {i}: {int(x[i])} != {int(y[i])}")
    bad = [i for i, (x, y) in enumerate(zip(a.frame_ids, b.frame_ids, strict=True)) if x != y]
    if bad:
        out.append(f"frame_id differs at message {bad[0]}")
    bad_cov = np.flatnonzero(np.any(a.covariances != b.covariances, axis=1))
    if bad_cov.size:
        out.append(f"covariance differs at message {int(bad_cov[0])}")
    close = np.isclose(a.values, b.values, rtol=rtol, atol=atol)
    bad_val = np.flatnonzero(~close.all(axis=1))
    if bad_val.size:
        i = int(bad_val[0])
        out.append(
            f"values differ at message {i} (max |diff| "
            f"{float(np.max(np.abs(a.values - b.values))):.3g})"
        )
    if a.custom_data != b.custom_data:
        out.append(f"custom_data differs: {a.custom_data} != {b.custom_data}")
    return out


def remove_bag(path: Path) -> None:
    """Delete a bag directory written by this project, and nothing else.

    Args:
        path: the bag directory.

    Raises:
        ReferenceOutputError: the directory holds anything besides ``metadata.yaml`` and
            ``<name>.mcap`` (then it is left alone).
    """
    expected = {"metadata.yaml", f"{path.name}.mcap"}
    present = {p.name for p in path.iterdir()}
    if not present <= expected or any(p.is_dir() for p in path.iterdir()):
        msg = (
            f"{path}: not removed: it holds {sorted(present - expected)} besides a bag "
            "written by make_bags"
        )
        raise ReferenceOutputError(msg)
    shutil.rmtree(path)


def write_manoeuvre_bag(
    out_dir: Path,
    reference: MotionReference,
    *,
    topic: str,
    covariance: ImuCovariance,
    custom_data: dict[str, str],
    force: bool = False,
) -> Path:
    """Write ``out_dir / reference.name`` (optionally replacing a bag written before).

    Args:
        out_dir: the folder of the bags.
        reference: the reference (its name is the bag name).
        topic: the topic.
        covariance: the covariances written into every message.
        custom_data: metadata key/value pairs.
        force: replace an existing bag written by make_bags.

    Returns:
        The bag directory.

    Raises:
        ReferenceOutputError: the bag exists (and ``force`` is false) or cannot be written.
    """
    target = out_dir / reference.name
    if target.exists() and force:
        remove_bag(target)
    out_dir.mkdir(parents=True, exist_ok=True)
    return write_reference_bag(
        target, reference, topic=topic, covariance=covariance, custom_data=custom_data
    )


__all__ = [
    "BagContent",
    "bag_content",
    "compare_bag_content",
    "remove_bag",
    "write_manoeuvre_bag",
]
