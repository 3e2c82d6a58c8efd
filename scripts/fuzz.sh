#!/usr/bin/env bash
# Runs one libFuzzer target for SECONDS: bash scripts/fuzz.sh TARGET SECONDS [libFuzzer args...]
# Targets: fuzz_obj fuzz_obj_pack fuzz_ply fuzz_json fuzz_npz fuzz_mask (fuzz/), or "all" (each for SECONDS).
# Builds preset `asan` (clang-14, ASan + UBSan, libFuzzer coverage) into build/asan, seeds
# the corpus build/asan/corpus/TARGET from the test data (../shared/testdata) and from inputs
# generated here, and keeps the corpus between runs. A crash leaves build/asan/crash-* (the
# input) and exits non-zero. Prints "TARGET: N executions in S s, corpus C inputs".
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 2 ]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
target="$1"; seconds="$2"; shift 2
all_targets="fuzz_obj fuzz_obj_pack fuzz_ply fuzz_json fuzz_npz fuzz_mask"
if [ "$target" = all ]; then
  for t in $all_targets; do bash "$0" "$t" "$seconds" "$@"; done
  exit 0
fi
case " $all_targets " in *" $target "*) ;; *) echo "fuzz.sh: unknown target '$target' (one of: $all_targets, all)" >&2; exit 2;; esac
command -v clang++-14 >/dev/null || bash scripts/setup.sh
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
[ -f build/asan/build.ninja ] || cmake --preset asan >/dev/null
cmake --build build/asan -j "${HOI_JOBS:-2}" --target "$target" >/dev/null

testdata="${HOI_TESTDATA_DIR:-$(cd .. && pwd)/shared/testdata}"
corpus="build/asan/corpus/$target"
mkdir -p "$corpus"
seed() { [ -f "$1" ] && head -c "${2:-4096}" "$1" > "$corpus/seed-$(basename "$1")-${2:-4096}" || true; }
if [ -z "$(ls -A "$corpus")" ]; then
  sheep="$testdata/open3dhoi/sheep"
  case "$target" in
    fuzz_obj)  seed "$sheep/obj_pcd_h_align.obj"; seed "$sheep/h_mesh.obj" 2048
               printf 'v 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 -1\n' > "$corpus/tri.obj";;
    fuzz_obj_pack) seed "$sheep/h_mesh.obj" 4096; seed "$sheep/obj_annot1.obj" 2048
               printf 'v -0 0.000 10\nv 1e-05 2 3\nf 1 2 3\nf 1/1/1 2//1 -1\r\nvt 0.5 0.25\n' > "$corpus/mixed.obj";;
    fuzz_ply)  printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n3 0 1 2\n' > "$corpus/tri.ply"
               printf 'ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\nend_header\n' > "$corpus/bin.ply"
               head -c 24 /dev/zero >> "$corpus/bin.ply";;
    fuzz_json) for f in "$sheep"/*.json; do seed "$f"; done
               seed "$testdata/smplx/cases.json" 4096;;
    fuzz_npz)  seed "$sheep/normals_smplx.npy" 65536; seed "$testdata/smplx/model_deflate.npz" 65536
               seed "$testdata/smplx/model_stored.npz" 65536;;
    fuzz_mask) seed "$sheep/person_mask.png" 65536; seed "$sheep/object_mask.png" 65536; seed "$sheep/image.jpg" 65536;;
  esac
fi
log="build/asan/$target.log"
set +e
(cd build/asan && "./fuzz/$target" -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 \
   -timeout=10 -print_final_stats=1 "$@" "corpus/$target") >"$log" 2>&1
rc=$?
set -e
execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
echo "$target: ${execs:-0} executions in ${seconds} s, corpus $(ls "$corpus" | wc -l) inputs (log $log)"
if [ $rc -ne 0 ]; then
  grep -E "ERROR|SUMMARY|crash-|Test unit written" "$log" | head -20 >&2
  exit $rc
fi
