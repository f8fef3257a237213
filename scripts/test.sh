#!/usr/bin/env bash
# Runs every test of the workspace (unit tests on the ROS-free cores, integration tests over DDS in
# separate processes). Expects scripts/setup.sh to have run (make test does both). Extra arguments
# go to pytest.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
# shellcheck source=scripts/env.sh
source scripts/env.sh
exec python -m pytest tests "$@"
