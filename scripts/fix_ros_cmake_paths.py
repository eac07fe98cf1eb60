"""Point the ROS wheels' exported CMake files at this venv's Python and numpy include folders.

The ros-jazzy-* wheels are built on another machine and their ``*.cmake``
files under ``<venv>/share/`` name that machine's folders
(``/opt/python/cp311-cp311/include/python3.11`` and its numpy include
folder). CMake then refuses the imported targets ("includes non-existent
path") when a package with ``rosidl_generate_interfaces`` is built. This
rewrites every such path that does not exist to
``sysconfig.get_paths()['include']`` or ``numpy.get_include()``. Idempotent:
a second run finds nothing to change. Prints how many files it changed.
"""
from __future__ import annotations

import os
import re
import sys
import sysconfig

PYTHON_INCLUDE = re.compile(r"[^;\"'\s]*/include/python3\.\d+")
NUMPY_INCLUDE = re.compile(r"[^;\"'\s]*/site-packages/numpy/(?:_core|core)/include")


def fix_text(text: str, python_include: str, numpy_include: str) -> str:
    """The text with every missing Python or numpy include folder replaced by this machine's."""
    def swap(new: str):
        return lambda m: m.group(0) if os.path.isdir(m.group(0)) else new
    text = NUMPY_INCLUDE.sub(swap(numpy_include), text)
    return PYTHON_INCLUDE.sub(swap(python_include), text)


def main(prefix: str = sys.prefix) -> int:
    import numpy

    python_include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    if not os.path.isfile(os.path.join(python_include, "Python.h")):
        sys.stderr.write(f"fix_ros_cmake_paths: no Python.h in {python_include} (install python3-dev)\n")
        return 1
    changed = 0
    for root, _dirs, files in os.walk(os.path.join(prefix, "share")):
        for name in files:
            if not name.endswith(".cmake"):
                continue
            path = os.path.join(root, name)
            with open(path, "r", encoding="utf-8", errors="surrogateescape") as f:
                text = f.read()
            if "/include/python3" not in text and "numpy" not in text:
                continue
            new = fix_text(text, python_include, numpy_include)
            if new != text:
                with open(path, "w", encoding="utf-8", errors="surrogateescape") as f:
                    f.write(new)
                changed += 1
    print(f"fix_ros_cmake_paths: {changed} CMake files changed under {prefix}/share")
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
