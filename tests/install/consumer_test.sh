#!/usr/bin/env bash
# The CMake package: installs the build into a temporary prefix, copies
# tests/consumer out of the source tree, and with the source tree hidden configures it with
# find_package(hoikit CONFIG), builds it and runs it (Co² of a synthetic sample against the
# closed-form value; the program exits non-zero on a mismatch).
# Usage: consumer_test.sh BUILD_DIR SOURCE_DIR
BUILD=$1 SRC=$2
source "$(dirname "$0")/common.sh"
P="$hoi_tmp/prefix"
cmake --install "$BUILD" --prefix "$P" > "$hoi_tmp/install.log" ||
  { cat "$hoi_tmp/install.log"; fail "cmake --install"; }
cp -r "$SRC/tests/consumer" "$hoi_tmp/consumer"
cat > "$hoi_tmp/run.sh" <<RUN
set -euo pipefail
cd "$hoi_tmp"
cmake -S consumer -B consumer-build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$P" \
      > configure.log 2>&1 || { cat configure.log; echo "FAIL: configure" >&2; exit 1; }
grep -q "hoikit $(sed -n 's/^project(hoikit VERSION \([0-9.]*\).*/\1/p' "$SRC/CMakeLists.txt") from $P/lib/cmake/hoikit" configure.log ||
  { cat configure.log; echo "FAIL: configure did not report the installed package" >&2; exit 1; }
cmake --build consumer-build > build.log 2>&1 || { cat build.log; echo "FAIL: build" >&2; exit 1; }
./consumer-build/hoi_consumer
RUN
hoi_hidden bash "$hoi_tmp/run.sh"
echo "consumer project OK"
