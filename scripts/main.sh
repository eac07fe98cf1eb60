#!/usr/bin/env bash
# Sets up the project and runs the main job: plans the default scenario and
# writes its results (plan.json, tree.json, summary.txt, plan.png, run.mcap).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup.sh"
cd "$root"
exec .venv/bin/uav-manip-plan "${SCENARIO:-square_on_surface}" --variant "${VARIANT:-1}" --out "${OUT:-results/${SCENARIO:-square_on_surface}-${VARIANT:-1}}" "$@"
