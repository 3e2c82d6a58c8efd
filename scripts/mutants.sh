#!/usr/bin/env bash
# Measures the test suite's strength with single-point mutations of the code.
#
#   bash scripts/mutants.sh [--list FILE] [--build-dir DIR] [--only REGEX] [--jobs N] [--timeout S]
#
# Each line of the list (default scripts/mutants.txt) names one mutation:
#
#   id ||| file ||| test target ||| old text ||| new text
#
# `id` is <module>-<n> (the score is reported per module); `old text` must occur exactly once
# in `file` (a repository path); `test target` is the CMake target of the GoogleTest binary
# that should catch it. Blank lines and lines starting with # are ignored.
#
# For each mutation: apply it, rebuild the target, run the binary, restore the file. The mutant
# is "killed" when the binary fails (a failed assertion, a crash or a time-out), "survived"
# when every test passes, and "stillborn" when it does not compile (not counted in the score).
# Files are restored on every exit path (also Ctrl-C), and a file with uncommitted changes is
# never mutated. At the end the touched targets are rebuilt from the restored sources.
# A developer tool: not part of the CI run (about 30 s to 2 min per mutant on 2 cores).
set -euo pipefail
cd "$(dirname "$0")/.."

list=scripts/mutants.txt
build=build/release
only=""
jobs="${HOI_JOBS:-2}"
timeout_s=600
while [ $# -gt 0 ]; do
  case "$1" in
    --list) list="$2"; shift 2 ;;
    --build-dir) build="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --timeout) timeout_s="$2"; shift 2 ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "mutants: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -f "$list" ] || { echo "mutants: no list file '$list'" >&2; exit 2; }
[ -f "$build/build.ninja" ] || { echo "mutants: '$build' is not a configured build (run scripts/build.sh first)" >&2; exit 2; }

sep=$'\x1f'
backup_dir=$(mktemp -d)
current_file=""
restore() {
  if [ -n "$current_file" ] && [ -f "$backup_dir/original" ]; then
    # A plain copy (not cp -p): the restored file gets a new mtime, so the next build recompiles it.
    cat "$backup_dir/original" > "$current_file"
    current_file=""
  fi
}
cleanup() { restore; rm -rf "$backup_dir"; }
trap cleanup EXIT
trap 'echo "mutants: interrupted; file restored" >&2; exit 130' INT TERM

declare -A total killed survived stillborn
targets_touched=()
results=()
n=0
while IFS= read -r line || [ -n "$line" ]; do
  case "$line" in ''|'#'*) continue ;; esac
  IFS="$sep" read -r id file target old new <<<"${line// ||| /$sep}"
  if [ -z "${new+x}" ] || [ -z "$old" ]; then
    echo "mutants: malformed line (need 5 fields): $line" >&2; exit 2
  fi
  if [ -n "$only" ] && ! [[ "$id" =~ $only ]]; then continue; fi
  module="${id%-*}"
  [ -f "$file" ] || { echo "mutants: $id: no file $file" >&2; exit 2; }
  if ! git diff --quiet -- "$file" 2>/dev/null; then
    echo "mutants: $id: $file has uncommitted changes; commit or stash them first" >&2; exit 2
  fi
  occurrences=$( { grep -F -o -- "$old" "$file" || true; } | wc -l)
  if [ "$occurrences" -ne 1 ]; then
    echo "mutants: $id: the old text occurs $occurrences times in $file (need exactly 1): $old" >&2; exit 2
  fi
  n=$((n + 1))
  total[$module]=$(( ${total[$module]:-0} + 1 ))
  cp "$file" "$backup_dir/original"
  current_file="$file"
  content=$(cat "$file"; printf x)
  content="${content%x}"
  printf '%s' "${content/"$old"/"$new"}" > "$file"
  [[ " ${targets_touched[*]} " == *" $target "* ]] || targets_touched+=("$target")
  log="$backup_dir/$id.log"
  start=$(date +%s)
  if ! cmake --build "$build" --target "$target" -j "$jobs" >"$log" 2>&1; then
    status=stillborn
    stillborn[$module]=$(( ${stillborn[$module]:-0} + 1 ))
    total[$module]=$(( ${total[$module]} - 1 ))
    detail="does not compile"
  else
    bin=$(find "$build" -type f -name "$target" -perm -u+x | head -n 1)
    [ -n "$bin" ] || { restore; echo "mutants: $id: no binary for target $target under $build" >&2; exit 2; }
    if (cd "$(dirname "$bin")" && timeout "$timeout_s" "./$target" --gtest_brief=1) >"$log" 2>&1; then
      status=survived
      survived[$module]=$(( ${survived[$module]:-0} + 1 ))
      detail="every test passed"
    else
      rc=$?
      status=killed
      killed[$module]=$(( ${killed[$module]:-0} + 1 ))
      failed=$( { grep -oE '^\[  FAILED  \] [A-Za-z0-9_/.]+' "$log" || true; } | sed 's/^\[  FAILED  \] //' | sort -u | head -n 3 | paste -sd, -)
      if [ -n "$failed" ]; then detail="failed: $failed"
      elif [ "$rc" -eq 124 ]; then detail="timed out"
      else detail="exit $rc (crash?)"; fi
    fi
  fi
  restore
  printf '%-12s %-9s %4ss  %s: %s\n' "$id" "$status" "$(( $(date +%s) - start ))" "$file" "$detail"
  results+=("$id $status")
done < "$list"

echo
echo "rebuilding ${targets_touched[*]:-nothing} from the restored sources"
for t in "${targets_touched[@]}"; do cmake --build "$build" --target "$t" -j "$jobs" >/dev/null; done

echo
printf '%-10s %6s %8s %6s %9s\n' module killed survived score stillborn
all_k=0; all_t=0
for m in $(printf '%s\n' "${!total[@]}" | sort); do
  k=${killed[$m]:-0}; t=${total[$m]}
  all_k=$((all_k + k)); all_t=$((all_t + t))
  printf '%-10s %6d %8d %5s%% %9d\n' "$m" "$k" "${survived[$m]:-0}" "$([ "$t" -gt 0 ] && echo $((100 * k / t)) || echo -)" "${stillborn[$m]:-0}"
done
echo "mutants: $all_k of $all_t killed ($n run)"
[ "$all_t" -eq 0 ] || [ "$all_k" -eq "$all_t" ] || exit 1
