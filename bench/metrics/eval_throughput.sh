#!/usr/bin/env bash
# Throughput of hoi-eval on generated samples: hoi-synth → hoi-store import → hoi-eval.
# Usage: bench/metrics/eval_throughput.sh BUILD_DIR [COUNT=1000] [JOBS=2] [WORK_DIR]
# Prints the wall time of each step and hoi-eval's samples per second.
set -euo pipefail
build=${1:?usage: eval_throughput.sh BUILD_DIR [COUNT] [JOBS] [WORK_DIR]}
count=${2:-1000}
jobs=${3:-2}
work=${4:-$(mktemp -d /tmp/hoi_eval_throughput.XXXXXX)}
mkdir -p "$work"
now() { date +%s.%N; }
t0=$(now)
"$build/apps/hoi-synth/hoi-synth" --out "$work/data" --count "$count" --jobs "$jobs" --seed 7 --log-level warn
t1=$(now)
"$build/apps/hoi-store/hoi-store" init "$work/store.hoidb" >/dev/null
"$build/apps/hoi-store/hoi-store" import "$work/store.hoidb" "$work/data" >/dev/null
t2=$(now)
rc=0
"$build/apps/hoi-eval/hoi-eval" "$work/store.hoidb" --methods coarse,ground_truth --reference ground_truth \
  --out "$work/eval" --jobs "$jobs" 2>"$work/eval.log" || rc=$?
t3=$(now)
[ "$rc" -le 2 ] || { echo "hoi-eval failed ($rc):"; tail "$work/eval.log"; exit 1; }
awk -v n="$count" -v j="$jobs" -v a="$t0" -v b="$t1" -v c="$t2" -v d="$t3" 'BEGIN {
  printf "samples %d, jobs %d\nhoi-synth  %.1f s\nimport     %.1f s\nhoi-eval   %.1f s (2 methods per sample) = %.1f samples/s\n",
         n, j, b - a, c - b, d - c, n / (d - c) }'
echo "outputs: $work/eval (exit status $rc)"
