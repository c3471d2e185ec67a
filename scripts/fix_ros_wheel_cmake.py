"""Point the ROS wheels' exported CMake files at this venv's Python, so an interface package builds.

The message packages on PyPI (geometry_msgs, std_msgs, ...) export CMake targets whose include
directories name the wheel builder's interpreter (``/opt/python/cp311-cp311/include/python3.11`` and
its numpy headers). CMake refuses an imported target with a path that does not exist, so any
``rosidl_generate_interfaces(... DEPENDENCIES geometry_msgs)`` fails in the generate step. This
rewrites those two paths, in ``<venv>/share/*/cmake/*.cmake`` only, to this interpreter's include
directory and numpy's. Idempotent: a second run changes nothing and says so.

    python scripts/fix_ros_wheel_cmake.py [VENV]
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

BUILDER_PYTHON_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILDER_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


def replacements() -> dict:
    import numpy

    return {
        BUILDER_NUMPY_INCLUDE: numpy.get_include(),  # the longer path first: it contains no other
        BUILDER_PYTHON_INCLUDE: sysconfig.get_paths()["include"],
    }


def fix(venv: Path) -> list:
    """Rewrite the builder's paths; the files changed."""
    changed = []
    subs = replacements()
    for path in sorted(venv.glob("share/*/cmake/*.cmake")):
        text = path.read_text()
        new = text
        for old, here in subs.items():
            new = new.replace(old, here)
        if new != text:
            path.write_text(new)
            changed.append(path)
    return changed


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    venv = Path(argv[0] if argv else sys.prefix)
    changed = fix(venv)
    if changed:
        names = sorted({p.parent.parent.name for p in changed})
        print(
            f"[setup] ROS wheel CMake exports now name this venv's Python headers: {len(changed)} files ({', '.join(names)})"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
