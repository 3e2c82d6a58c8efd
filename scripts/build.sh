#!/usr/bin/env bash
# Configures and builds hoikit with a CMake preset (default: release) using all cores
# (at most HOI_JOBS, default 2). Installs missing packages first.
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-release}"
bash scripts/setup.sh
# ccache: hash paths relative to the checkout so clones in other folders share the cache.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
jobs="${HOI_JOBS:-$(nproc)}"
[ "$jobs" -gt 2 ] 2>/dev/null && [ -z "${HOI_JOBS:-}" ] && jobs=2
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$jobs"
