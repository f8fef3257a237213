#!/usr/bin/env bash
# Run a scenario through the real node graph (plant, autopilot, controller, ABS, scenario as separate
# processes on a private ROS domain), print its summary and where its files are.
#   scripts/run_scenario.sh scenarios/paper_bend100_rr_burst_iesp.yaml [--controller linear] [--quiet]
# Exit 0: ran to the end; 1: a node failed or timed out; 2: invalid scenario; 130: Ctrl-C.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m iesp_tools.run "$@"
