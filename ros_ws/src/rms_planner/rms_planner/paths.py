"""Where the project's configuration and bags are found.

Search order for the project root (the folder holding ``config/`` and ``bags/``):

1. the ``RMS_ROOT`` environment variable (``env.sh`` sets it),
2. the current directory or one of its parents holding ``config/robot.yaml``,
3. the installed share directory of ``rms_planner`` (config and bags are installed there).
"""

from __future__ import annotations

import os
from pathlib import Path

from rms_planner.errors import RobotModelError

_MARKER = Path("config") / "robot.yaml"


def project_root() -> Path:
    """Return the project root holding ``config/`` and ``bags/``.

    Raises:
        RobotModelError: if no such folder is found.
    """
    env = os.environ.get("RMS_ROOT")
    if env:
        root = Path(env).expanduser().resolve()
        if (root / _MARKER).is_file():
            return root
        msg = f"RMS_ROOT={env!r} does not contain {_MARKER}"
        raise RobotModelError(msg)
    here = Path.cwd().resolve()
    for candidate in (here, *here.parents):
        if (candidate / _MARKER).is_file():
            return candidate
    source_root = Path(__file__).resolve().parents[4]
    if (source_root / _MARKER).is_file():
        return source_root
    try:
        from ament_index_python.packages import (  # noqa: PLC0415
            PackageNotFoundError,
            get_package_share_directory,
        )

        share = Path(get_package_share_directory("rms_planner"))
        if (share / _MARKER).is_file():
            return share
    except (ImportError, PackageNotFoundError):
        pass
    msg = f"cannot find the rms project root ({_MARKER}): set RMS_ROOT or run from the repository"
    raise RobotModelError(msg)


def config_dir() -> Path:
    """Return the folder with the robot description, limits and planner parameters."""
    return project_root() / "config"


def bags_dir() -> Path:
    """Return the folder with the reference manoeuvre bags."""
    return project_root() / "bags"


__all__ = ["bags_dir", "config_dir", "project_root"]
