#!/usr/bin/env bash
# Sanitizer runs (scripts/test.sh runs `asan` by default; HOI_SANITIZE=all adds `tsan`):
#   asan  preset asan (clang-14, -O1, AddressSanitizer + UBSan, libFuzzer coverage): the core and
#         store suites, the hoi-store/hoi-eval CLI suite (instrumented hoi-store and hoi-eval on
#         hostile inputs), then every libFuzzer target for HOI_FUZZ_SECONDS (default 10) each
#         through scripts/fuzz.sh, from the same build;
#   tsan  ThreadSanitizer (preset tsan): the core suite (thread pool, ParallelFor), the store
#         suite (connections, leases, concurrent writers) and the optimizer's threaded tests.
# Each builds only what it runs, in build/<preset>, and runs the test executables directly
# (every test case in one process). Any report fails the run.
#   bash scripts/sanitize.sh [asan|tsan|all]
set -euo pipefail
cd "$(dirname "$0")/.."
which="${1:-all}"
jobs="${HOI_JOBS:-2}"
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1

run_preset() {
  local preset=$1; shift
  local targets=("$@")
  cmake --preset "$preset" >/dev/null
  local start=$SECONDS
  cmake --build --preset "$preset" -j "$jobs" --target "${targets[@]}"
  echo "sanitize: $preset build of ${targets[*]} took $((SECONDS - start)) s"
}

run_test() {  # PRESET EXE [gtest args]
  local preset=$1 exe=$2; shift 2
  local path
  path=$(find "build/$preset" -type f -name "$exe" -perm -u+x | head -1)
  [ -n "$path" ] || { echo "sanitize: $exe not built in build/$preset" >&2; exit 1; }
  local start=$SECONDS
  HOI_TESTDATA="$PWD/../shared/testdata" "$path" --gtest_brief=1 "$@"
  echo "sanitize: $preset $exe passed in $((SECONDS - start)) s"
}

if [ "$which" = asan ] || [ "$which" = all ]; then
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  run_preset asan hoi_core_tests hoi_store_tests hoi_store_cli_tests fuzz_obj fuzz_obj_pack fuzz_ply fuzz_json fuzz_npz fuzz_mask
  run_test asan hoi_core_tests
  run_test asan hoi_store_tests
  run_test asan hoi_store_cli_tests
  start=$SECONDS
  bash scripts/fuzz.sh all "${HOI_FUZZ_SECONDS:-10}"
  echo "sanitize: asan fuzzing took $((SECONDS - start)) s"
fi
if [ "$which" = tsan ] || [ "$which" = all ]; then
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
  run_preset tsan hoi_core_tests hoi_store_tests hoi_splat_tests
  run_test tsan hoi_core_tests
  run_test tsan hoi_store_tests
  run_test tsan hoi_splat_tests --gtest_filter='*Thread*:*Parallel*:*Jobs*'
fi
