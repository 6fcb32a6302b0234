"""Rewrite build-machine paths in the ROS wheels' exported CMake files.

The ``ros-jazzy-*`` wheels were built in a manylinux container; their exported CMake
files name that machine's Python include directory and numpy include directory. CMake's
generate step fails on them, so they are rewritten to this interpreter's paths.
Idempotent: a second run finds nothing to change.

Usage: ``python tools/fix_cmake_paths.py VENV``
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

import numpy

BUILD_MACHINE_PATHS = {
    "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include": (
        numpy.get_include()
    ),
    "/opt/python/cp311-cp311/include/python3.11": sysconfig.get_paths()["include"],
}


def fix(venv: Path) -> int:
    """Rewrite every ``*.cmake`` file under ``venv/share``; return how many changed."""
    changed = 0
    for path in sorted((venv / "share").rglob("*.cmake")):
        text = path.read_text(encoding="utf-8")
        new = text
        for old, replacement in BUILD_MACHINE_PATHS.items():
            new = new.replace(old, replacement)
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed += 1
    return changed


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: fix_cmake_paths.py VENV")
    n = fix(Path(sys.argv[1]))
    print(f"[setup] CMake path fix: {n} file(s) rewritten")
