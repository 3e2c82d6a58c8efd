#!/usr/bin/env bash
# The whole test suite: setup, the format check (scripts/format.sh --check: every tracked .h/.cc
# as the pinned clang-format-14 formats it), the build (release preset: -Werror on our code), every CTest
# test (GUI tests start their own xvfb-run, so no display is needed), then
# scripts/sanitize.sh asan: from one clang-14 build, the core, store and store/eval CLI suites
# under ASan + UBSan and every libFuzzer target for HOI_FUZZ_SECONDS (default 10) seconds each
# (about 7 min on 2 cores from a cold cache, measured). HOI_SANITIZE=all adds the TSan run,
# HOI_SANITIZE=0 skips the sanitizers.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/format.sh --check
bash scripts/build.sh release
ctest --preset release -j "${HOI_JOBS:-2}" --timeout 600 "$@"
sanitize="${HOI_SANITIZE:-asan}"
case "$sanitize" in
  0) ;;
  asan | tsan | all) bash scripts/sanitize.sh "$sanitize" ;;
  *) echo "test.sh: HOI_SANITIZE must be 0, asan, tsan or all (got '$sanitize')" >&2; exit 2 ;;
esac
