#!/usr/bin/env bash
# Runs every test of the workspace (unit tests on the ROS-free cores, integration tests over DDS in
# separate processes). Expects scripts/setup.sh to have run (make test does both). Extra arguments
# go to pytest; test paths among them replace the default (pytest.ini's testpaths = tests), so
# `make test PYTEST_ARGS=tests/unit/test_metrics.py::test_spin_is_the_first_sample_past_90_deg` runs that test alone.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
# shellcheck source=scripts/env.sh
source scripts/env.sh
exec python -m pytest "$@"
