"""Print exact pins of the running environment's pip-installed distributions.

Only ``*.dist-info`` distributions count: the ROS wheels also ship ``*.egg-info`` folders
of their inner packages, which are not installable names on PyPI.
"""

from __future__ import annotations

import importlib.metadata as md
from pathlib import Path

HEADER = """\
# Exact pins of every Python distribution in the rms environment (one file, used as
# pip constraints by tools/setup.sh). Regenerate with `make pins` after changing
# requirements.txt; do not edit versions by hand without re-running the tests."""


def main() -> None:
    """Print the header and one ``name==version`` line per distribution, sorted."""
    rows = set()
    for dist in md.distributions():
        name = dist.metadata["Name"]
        path = getattr(dist, "_path", None)
        if name is None or path is None or Path(str(path)).suffix != ".dist-info":
            continue
        rows.add(f"{name.lower().replace('_', '-')}=={dist.version}")
    print(HEADER)
    for row in sorted(rows):
        print(row)


if __name__ == "__main__":
    main()
