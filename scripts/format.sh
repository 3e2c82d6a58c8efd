#!/usr/bin/env bash
# Formats hoikit's C++ sources with the pinned clang-format (Debian 12's clang-format-14, the
# style in .clang-format). With --check it changes nothing and fails, listing the files, when
# any file differs from its formatted self (CI runs it so: scripts/test.sh).
#   bash scripts/format.sh [--check] [FILE...]     (default: every tracked .h/.cc)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=clang-format-14
command -v "$fmt" >/dev/null || { echo "format: $fmt not found (scripts/setup.sh installs it)" >&2; exit 2; }
check=0
if [ "${1:-}" = "--check" ]; then check=1; shift; fi
if [ $# -gt 0 ]; then files=("$@"); else mapfile -t files < <(git ls-files '*.cc' '*.h'); fi
if [ "$check" -eq 0 ]; then
  "$fmt" -i --style=file "${files[@]}"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  if ! "$fmt" --style=file --dry-run -Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "format: ${#bad[@]} of ${#files[@]} files differ from $fmt's formatting (run: bash scripts/format.sh):" >&2
  printf '  %s\n' "${bad[@]}" >&2
  exit 1
fi
echo "format: ${#files[@]} files formatted as $fmt formats them"
