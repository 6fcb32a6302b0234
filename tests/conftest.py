"""Shared pytest configuration of the rms test suite.

ROS isolation: every pytest session picks its own ``ROS_DOMAIN_ID`` and restricts
discovery to this host, so in-process node tests never talk to other runs on the machine.
This happens at import time, before any test module imports rclpy.
"""

from __future__ import annotations

import os
import random
from collections.abc import Iterator
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]

os.environ.setdefault("RMS_ROOT", str(REPO_ROOT))
os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rclpy_context() -> Iterator[None]:
    """Initialise rclpy for one test and shut it down afterwards.

    ``with rclpy.init():`` does not work with the Jazzy wheels (init returns None), so
    this uses ``rclpy.init()`` / ``rclpy.try_shutdown()``.
    """
    import rclpy

    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()
