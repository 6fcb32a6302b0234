"""One playback run as a sequence of 12 ms samples that can be cut short safely (pure).

A session plays, in order: an optional lead-in (the approach move to the first point),
the trajectory's samples, and, if the trajectory ends moving, a stop ramp. A stop or
preemption request (from another thread) replaces whatever is left by a stop ramp from
the last state sent, so the command never jumps.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rms_playback.robot_model import JointLimits
from rms_playback.sampler import Samples, stop_ramp

END_REST_VELOCITY = 1e-9
"""A trajectory ending slower than this (rad/s, m/s) on every axis needs no stop ramp."""


@dataclass(frozen=True)
class Command:
    """One joint command.

    Attributes:
        positions: rad / m, robot joint order.
        velocities: rad/s / m/s.
        accelerations: rad/s^2 / m/s^2.
        phase: "approach", "trajectory" or "stop".
        trajectory_time_s: time in the trajectory (only in phase "trajectory"), else -1.
    """

    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    accelerations: NDArray[np.float64]
    phase: str
    trajectory_time_s: float


class PlaybackSession:
    """Samples of one playback, with a thread-safe stop request.

    Args:
        trajectory: the trajectory's playback samples.
        trajectory_times_s: their times in the trajectory, s.
        limits: joint limits (for the stop ramps).
        period_s: the playback period, s.
        lead_in: samples played before the trajectory (the approach move), or None.
    """

    def __init__(
        self,
        trajectory: Samples,
        trajectory_times_s: NDArray[np.float64],
        limits: JointLimits,
        *,
        period_s: float,
        lead_in: Samples | None = None,
    ) -> None:
        self._limits = limits
        self._period_s = period_s
        n = trajectory.positions.shape[1]
        lead = lead_in if lead_in is not None else Samples.empty(n)
        self.lead_in_ticks = len(lead)
        self.trajectory_ticks = len(trajectory)
        end_velocity = trajectory.velocities[-1]
        if np.all(np.abs(end_velocity) <= END_REST_VELOCITY):
            tail = Samples.empty(n)
        else:
            tail = stop_ramp(trajectory.positions[-1], end_velocity, limits, period_s=period_s)
        self._samples = lead.concat(trajectory).concat(tail)
        self._phases = (
            ["approach"] * len(lead) + ["trajectory"] * len(trajectory) + ["stop"] * len(tail)
        )
        self._times = np.concatenate(
            [np.full(len(lead), -1.0), trajectory_times_s, np.full(len(tail), -1.0)]
        )
        self._index = 0
        self._lock = threading.Lock()
        self._stop_reason: str | None = None
        self._ramping = False
        self._last: Command | None = None

    def request_stop(self, reason: str) -> None:
        """Ask the session to stop (decelerate to rest from the last command sent).

        Args:
            reason: why ("stopped", "preempted", "shutdown"); the first request wins.
        """
        with self._lock:
            if self._stop_reason is None:
                self._stop_reason = reason

    @property
    def stop_reason(self) -> str | None:
        """The reason of the stop request, or None if none was made."""
        with self._lock:
            return self._stop_reason

    @property
    def completed(self) -> bool:
        """True if the whole trajectory was played (no stop cut it short)."""
        return not self._ramping and self._index >= len(self._phases)

    def next_command(self) -> Command | None:
        """Return the next command, or None when the session is over."""
        with self._lock:
            stop = self._stop_reason is not None
        if stop and not self._ramping:
            self._ramping = True
            if self._last is not None:
                ramp = stop_ramp(
                    self._last.positions,
                    self._last.velocities,
                    self._limits,
                    period_s=self._period_s,
                )
            else:
                ramp = Samples.empty(self._samples.positions.shape[1])
            self._samples = ramp
            self._phases = ["stop"] * len(ramp)
            self._times = np.full(len(ramp), -1.0)
            self._index = 0
        if self._index >= len(self._phases):
            return None
        i = self._index
        self._index += 1
        command = Command(
            positions=self._samples.positions[i].copy(),
            velocities=self._samples.velocities[i].copy(),
            accelerations=self._samples.accelerations[i].copy(),
            phase=self._phases[i],
            trajectory_time_s=float(self._times[i]),
        )
        self._last = command
        return command

    def has_more(self) -> bool:
        """True if :meth:`next_command` would return a command (or a stop is pending)."""
        with self._lock:
            stop_pending = self._stop_reason is not None and not self._ramping
        return self._index < len(self._phases) or stop_pending


__all__ = ["END_REST_VELOCITY", "Command", "PlaybackSession"]
