#!/usr/bin/env bash
# Runs scripts/demo.sh --no-build on a small set and checks what it wrote.
# Usage: check_demo.sh SOURCE_DIR BUILD_DIR OUT_DIR
set -euo pipefail
src="$1" build="$2" out="$3"
fail() { echo "check_demo: $*" >&2; exit 1; }

HOI_BUILD_DIR="$build" bash "$src/scripts/demo.sh" --no-build --count 2 --seed 3 --out "$out" \
  --ablation --set iterations.stage1=8 --set iterations.stage2=4 > "$out.stdout.txt" 2>&1 ||
  { cat "$out.stdout.txt"; fail "scripts/demo.sh exited non-zero"; }

report="$out/report/README.md"
[ -f "$report" ] || fail "no report at $report"
grep -q "Report: $out/report/README.md" "$out.stdout.txt" || fail "the demo did not say where the report is"
# Every stage evaluated, on both samples; the ground truth against itself is exactly zero.
for m in ground_truth input coarse optimized; do
  grep -Eq "^\| $m \| 2 \|" "$report" || fail "no row for $m over 2 samples in $report"
done
grep -Eq '^\| ground_truth \| 2 \| 0\.000 \| 0\.00 \| 0\.00 \| 0\.00 \| 0\.000 \| 0\.00 \| 0\.00 \|' "$report" ||
  fail "ground_truth against itself is not all zeros in $report"
# The step table names the optimizer and the ablation.
grep -q '^| hoi-optimize | [0-9]' "$report" || fail "no hoi-optimize time in the step table"
grep -q '^| ablation (every preset) | [0-9]' "$report" || fail "no ablation time in the step table"
# The ablation table: the input and every preset over 2 samples, with the comparison columns.
for p in "coarse (input)" gs-only gs+depth gs+colli gs+depth+colli full silhouette; do
  grep -Fq "| $p | 2 |" "$report" || fail "no ablation row for '$p' over 2 samples"
done
grep -Eq '^\| full \| 2 \|.*\| [0-2]/2 \| [0-2]/2 \| [0-2]/2 \|$' "$report" ||
  fail "the full row lacks its better-than-coarse and better-than-gs-only counts"
# Overlays: before and after of each sample shown, real PNGs.
n=0
for f in $(grep -o 'overlays/[^)]*\.png' "$report"); do
  [ "$(head -c 8 "$out/report/$f" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
    fail "$out/report/$f is not a PNG"
  n=$((n + 1))
done
[ "$n" -ge 2 ] && [ $((n % 2)) -eq 0 ] || fail "expected a before and an after image per sample shown, found $n images"
echo "check_demo: ok ($n overlays)"
