"""Exception types of rms_playback, one per concern.

rms_playback does not import rms_planner (the dependency runs the other way), so it has
its own small hierarchy. Messages name the field, point index, joint and values.
"""

from __future__ import annotations


class PlaybackError(Exception):
    """Base class of all errors raised on purpose by rms_playback."""


class RobotDescriptionError(PlaybackError):
    """The URDF, the limits YAML or the project root cannot be found or is invalid."""


class TrajectoryValidationError(PlaybackError):
    """A joint trajectory is rejected before anything moves (one rule per message)."""


class RecorderError(PlaybackError):
    """A recording cannot be opened, written or closed."""


class ExportError(PlaybackError):
    """A recording cannot be exported to Rerun."""


__all__ = [
    "ExportError",
    "PlaybackError",
    "RecorderError",
    "RobotDescriptionError",
    "TrajectoryValidationError",
]
