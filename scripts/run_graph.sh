#!/usr/bin/env bash
# Start nodes of the IESP graph, each as its own process, on a private ROS_DOMAIN_ID with discovery
# limited to this machine; Ctrl-C, or any node exiting, stops all of them (process groups: SIGINT,
# then SIGTERM, then SIGKILL). Exit 0 when all ended cleanly, 1 when a node failed, 130 on Ctrl-C.
#
#   scripts/run_graph.sh 'iesp_vehicle_sim plant --ros-args -p control_period:=0.005' 'iesp_controller iesp'
#   scripts/run_graph.sh --help
#
# Nodes are started with `ros2 run PKG EXE` where the ros2 command exists, and with the same
# installed executable (install/PKG/lib/PKG/EXE) where it does not (the PyPI wheels).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
# shellcheck source=scripts/env.sh
source "$ROOT/scripts/env.sh"
exec python -m iesp_common.launch "$@"
