#!/usr/bin/env bash
# The whole test suite: setup, build (release preset), then every CTest test. GUI tests
# start their own xvfb-run, so no display is needed.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh release
ctest --preset release -j "${HOI_JOBS:-2}" --timeout 600 "$@"
# Opt-in: HOI_FUZZ_SECONDS=N also runs every libFuzzer target for N seconds (scripts/fuzz.sh;
# builds preset `fuzz` with clang-14 first, several minutes on 2 cores).
if [ "${HOI_FUZZ_SECONDS:-0}" -gt 0 ] 2>/dev/null; then
  bash scripts/fuzz.sh all "$HOI_FUZZ_SECONDS"
fi
