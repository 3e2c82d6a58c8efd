#!/usr/bin/env bash
# The whole test suite: setup, the build (release preset: -Werror on our code), every CTest
# test. GUI tests start their own xvfb-run, so no display is needed. HOI_SANITIZE=1 also runs
# scripts/sanitize.sh all (ASan+UBSan and TSan on the core, store and optimizer suites; two
# more builds, so opt-in until their cost on CI's 2 cores is measured).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh release
ctest --preset release -j "${HOI_JOBS:-2}" --timeout 600 "$@"
if [ "${HOI_SANITIZE:-0}" != 0 ]; then
  bash scripts/sanitize.sh all
fi
# Opt-in: HOI_FUZZ_SECONDS=N also runs every libFuzzer target for N seconds (scripts/fuzz.sh;
# builds preset `fuzz` with clang-14 first, several minutes on 2 cores).
if [ "${HOI_FUZZ_SECONDS:-0}" -gt 0 ] 2>/dev/null; then
  bash scripts/fuzz.sh all "$HOI_FUZZ_SECONDS"
fi
