#!/usr/bin/env bash
# The whole test suite: setup, build (release preset), then every CTest test. GUI tests
# start their own xvfb-run, so no display is needed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh release
ctest --preset release -j "${HOI_JOBS:-2}" --timeout 600 "$@"
