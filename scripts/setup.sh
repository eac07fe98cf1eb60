#!/usr/bin/env bash
# Creates .venv at the repository root and installs everything the project needs,
# pinned in requirements.txt (Python) and test/js/package-lock.json (Node, for the
# Foxglove parser checks). Safe to run again: it only installs what is missing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
PY="${PYTHON:-python3}"
PYTHON="$PY" scripts/system-packages.sh  # Debian packages, only those missing
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv" >&2
  "$PY" -m venv .venv
fi
stamp=.venv/.requirements.sha
want="$(cat requirements.txt setup.py scripts/fix_ros_cmake_paths.py | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: installing Python packages (requirements.txt)" >&2
  .venv/bin/python -m pip install --quiet --disable-pip-version-check -r requirements.txt
  .venv/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
  # setup.cfg puts the package's executables under lib/uav_manip_planner (where
  # `ros2 run` looks); the command-line tools also go on the venv's PATH.
  for exe in uav-manip-plan uav-manip-bench uav-manip-fly; do
    ln -sf "../lib/uav_manip_planner/$exe" ".venv/bin/$exe"
  done
  # the ROS wheels' CMake files name their build machine's include folders: point them
  # at this venv's (needed by colcon to build uav_manip_msgs; idempotent)
  .venv/bin/python scripts/fix_ros_cmake_paths.py >&2
  echo "$want" > "$stamp"
fi
if [ -f test/js/package.json ]; then
  if [ ! -d test/js/node_modules ] || [ test/js/package-lock.json -nt test/js/node_modules ]; then
    echo "setup: installing Node packages (test/js)" >&2
    (cd test/js && npm ci --silent --no-audit --no-fund)
    touch test/js/node_modules
  fi
fi
