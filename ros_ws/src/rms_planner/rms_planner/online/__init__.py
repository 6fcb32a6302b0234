"""The online planner the thesis compares against (SPEC §10, thesis §3.1.2, §3.2).

A classical washout filter with tilt coordination turns the reference into a Cartesian
head motion that fits the workspace; one small QP per 12 ms step maps it to joint
accelerations within the q, q_dot, q_ddot limits (braking distance included). The start
pose maximises the head's translational acceleration capability
(:mod:`rms_planner.online.start_pose`). Pure core: no rclpy.
"""

from __future__ import annotations

from rms_planner.online.config import OnlineConfig, load_online_config
from rms_planner.online.planner import OnlinePlanner, OnlineResult, online_warm_start, plan_online
from rms_planner.online.washout import ClassicalWashout, WashoutConfig

__all__ = [
    "ClassicalWashout",
    "OnlineConfig",
    "OnlinePlanner",
    "OnlineResult",
    "WashoutConfig",
    "load_online_config",
    "online_warm_start",
    "plan_online",
]
