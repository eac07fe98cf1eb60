#!/usr/bin/env bash
# Installs the Debian packages the project needs when they are missing: Node.js and
# npm (the Foxglove parser checks of the tests), the venv module of Python 3, and
# cmake, g++ and the Python headers (colcon's build of uav_manip_msgs).
# scripts/setup.sh calls it; it does nothing when all are there, else it needs root or sudo.
set -euo pipefail
need=()
command -v node >/dev/null 2>&1 || need+=(nodejs)
command -v npm >/dev/null 2>&1 || need+=(npm)
"${PYTHON:-python3}" -c "import venv, ensurepip" >/dev/null 2>&1 || need+=(python3-venv)
# colcon builds the interface package uav_manip_msgs (C and C++ type support, Python bindings)
command -v cmake >/dev/null 2>&1 || need+=(cmake)
command -v g++ >/dev/null 2>&1 || need+=(g++)
"${PYTHON:-python3}" -c "import os, sysconfig, sys; sys.exit(not os.path.isfile(os.path.join(sysconfig.get_paths()['include'], 'Python.h')))" \
  || need+=(python3-dev)
[ ${#need[@]} -eq 0 ] && exit 0
echo "setup: installing Debian packages: ${need[*]}" >&2
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq "${need[@]}"
