#!/usr/bin/env bash
# hoikit's main job, end to end, on data it generates itself:
#   setup + build → hoi-synth (synthetic HOI samples with ground truth) → hoi-store import →
#   hoi-coarse (depth-based coarse alignment) → hoi-optimize (when built) → hoi-eval
#   (perturbed input vs coarse vs optimized against ground_truth) → a report folder with the
#   table and overlay PNGs (photo with projected meshes, before and after).
#
# Usage: bash scripts/demo.sh [--count N] [--seed S] [--camera osx|ordinary] [--out DIR]
#                             [--profile realistic|ideal] [--jobs N] [--optimize-count K]
#                             [--ablation] [--set key=value]... [--no-build] [--full-build]
#   --profile P   hoi-synth's input profile (docs/synth.md): realistic (default: depth, masks,
#                 object mesh, human fit and focal as a real pipeline gets them; the coarse pose
#                 is then off by about 20 cm, mostly along the viewing ray) or ideal (exact inputs)
#   --optimize-count K  run hoi-optimize on the first K samples only (default: all)
#   --ablation    also run every optimizer preset (scripts/preset_tables.sh, the paper's
#                 Tables 1 and 2 in form) on the same samples and put the table in the report;
#                 about 5 more minutes for 20 samples on 2 cores
#   --set k=v     an optimizer config override, passed to every hoi-optimize
#   --out DIR     where everything goes (default: demo_out; emptied first)
#   --no-build    use the binaries already built (in build/release, or $HOI_BUILD_DIR)
#   --full-build  build everything with scripts/build.sh release (default: only the demo's
#                 CLIs, which keeps a clean build on 2 cores well under 10 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

count=20 seed=1 camera=osx out=demo_out build=targets jobs="${HOI_JOBS:-2}" optimize_count="" profile=realistic
ablation=0 sets=()
cmdline="bash scripts/demo.sh $*"
while [ $# -gt 0 ]; do
  case "$1" in
    --count) count="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --camera) camera="$2"; shift 2 ;;
    --profile) profile="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --optimize-count) optimize_count="$2"; shift 2 ;;
    --ablation) ablation=1; shift ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --no-build) build=none; shift ;;
    --full-build) build=full; shift ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "demo: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

t_start=$(date +%s)
stamp() { echo "[demo $(( $(date +%s) - t_start ))s] $*"; }

# 1. Setup and build.
bin="${HOI_BUILD_DIR:-$root/build/release}/apps"
case "$build" in
  full)
    stamp "setup + full build (scripts/build.sh release)"
    bash scripts/build.sh release ;;
  targets)
    stamp "setup + build of the demo's tools (preset release)"
    bash scripts/setup.sh
    cmake --preset release >/dev/null
    targets=()
    known="$(ninja -C build/release -t targets all 2>/dev/null || true)"
    for t in hoi-synth hoi-store hoi-coarse hoi-optimize hoi-eval; do
      # Only targets this checkout defines (modules still being written are skipped).
      if grep -q "^$t: phony" <<< "$known"; then targets+=("$t"); fi
    done
    cmake --build --preset release -j "$jobs" --target "${targets[@]}" ;;
  none) stamp "no build (--no-build)" ;;
esac
t_built=$(date +%s)

have() { [ -x "$bin/$1/$1" ]; }
for t in hoi-synth hoi-store hoi-coarse; do
  have "$t" || { echo "demo: $bin/$t/$t is missing; it is required (build failed?)" >&2; exit 1; }
done

mkdir -p "$out"
out="$(cd "$out" && pwd)"
rm -rf "$out/dataset" "$out/store.hoidb" "$out/store.hoidb-wal" "$out/store.hoidb-shm" "$out/meshes" \
       "$out/eval" "$out/report" "$out/optimize"
report="$out/report"
mkdir -p "$report/overlays"
log="$out/demo.log"
: > "$log"
run() { echo "+ $*" >> "$log"; "$@" 2>> "$log"; }

# 2. Synthetic data.
stamp "hoi-synth: $count samples, seed $seed, camera $camera, profile $profile"
t0=$(date +%s)
run "$bin/hoi-synth/hoi-synth" --out "$out/dataset" --count "$count" --seed "$seed" --camera "$camera" \
    --profile "$profile" --jobs "$jobs" > "$out/synth.txt"
t_synth=$(( $(date +%s) - t0 ))

# 3. Store.
stamp "hoi-store: init + import"
t0=$(date +%s)
run "$bin/hoi-store/hoi-store" init "$out/store.hoidb" > /dev/null
run "$bin/hoi-store/hoi-store" import "$out/store.hoidb" "$out/dataset" > "$out/import.txt"
t_import=$(( $(date +%s) - t0 ))

# 4. Coarse alignment.
stamp "hoi-coarse: depth-based coarse alignment"
t0=$(date +%s)
run "$bin/hoi-coarse/hoi-coarse" "$out/store.hoidb" --jobs "$jobs" --mesh-out "$out/meshes" > "$out/coarse.txt" || {
  echo "demo: hoi-coarse reported failures (see $log)"; }
t_coarse=$(( $(date +%s) - t0 ))

# 5. Optimizer (when it exists).
methods="ground_truth,input,coarse"
optimize_note="" t_optimize=""
if have hoi-optimize; then
  stamp "hoi-optimize: HOI-Gaussian optimizer"
  t0=$(date +%s)
  opt_args=()
  if [ -n "$optimize_count" ]; then
    for name in $("$bin/hoi-store/hoi-store" list "$out/store.hoidb" | head -n "$optimize_count"); do
      opt_args+=(--sample "$name")
    done
  fi
  if run "$bin/hoi-optimize/hoi-optimize" "$out/store.hoidb" --jobs 1 --out "$out/optimize" \
       --part-map "$out/dataset/models/part_map.json" "${opt_args[@]}" "${sets[@]}" > "$out/optimize.txt"; then
    methods="ground_truth,input,coarse,optimized"
    t_optimize=$(( $(date +%s) - t0 ))
    optimize_note="hoi-optimize ran in $t_optimize s (outputs in optimize/)."
  else
    optimize_note="hoi-optimize exists but failed (see demo.log); the optimized stage is not evaluated."
    echo "demo: $optimize_note"
  fi
else
  optimize_note="hoi-optimize is not built yet in this checkout: the optimized stage is skipped."
  stamp "$optimize_note"
fi

# 6. Evaluation.
table=""
if have hoi-eval; then
  stamp "hoi-eval: $methods against ground_truth"
  t0=$(date +%s)
  if run "$bin/hoi-eval/hoi-eval" "$out/store.hoidb" --methods "$methods" --reference ground_truth \
       --out "$out/eval" --jobs "$jobs" > "$out/eval.txt"; then
    table="$(cat "$out/eval/report.md")"
  else
    table="hoi-eval failed (see demo.log)."
  fi
  t_eval=$(( $(date +%s) - t0 ))
else
  table="hoi-eval is not built yet in this checkout: no metric table."
  t_eval=0
  stamp "$table"
fi

# 6b. Every preset (--ablation): scripts/preset_tables.sh on the same synthetic set (it
# regenerates it: same seed, same bytes) into its own store, one stage per preset.
ablation_md="" t_ablation=""
if [ "$ablation" = 1 ]; then
  stamp "ablation: every optimizer preset (scripts/preset_tables.sh)"
  t0=$(date +%s)
  if HOI_BUILD_DIR="${bin%/apps}" bash scripts/preset_tables.sh --count "$count" --seed "$seed" \
       --camera "$camera" --profile "$profile" --out "$out/ablation" "${sets[@]}" > /dev/null 2>> "$log"; then
    ablation_md="$(cat "$out/ablation/tables.md")"
  else
    ablation_md="scripts/preset_tables.sh failed (see demo.log and ablation/preset_tables.log)."
    echo "demo: $ablation_md"
  fi
  t_ablation=$(( $(date +%s) - t0 ))
fi

# 7. Overlays of a few samples: before (perturbed input) and after (coarse, optimized).
stamp "overlays"
n=0
overlay_md=""
# The first sample of each category (up to six).
for dir in $(for c in $(find "$out/dataset" -mindepth 1 -maxdepth 1 -type d ! -name models | sort); do
               find "$c" -mindepth 1 -maxdepth 1 -type d -name 'synth_*' | sort | head -n 1
             done | head -n 6); do
  name="$(basename "$(dirname "$dir")")/$(basename "$dir")"
  safe="${name//\//_}"
  run "$bin/hoi-synth/hoi-synth" overlay "$dir" "$report/overlays/${safe}_before.png" \
      --mesh "$dir/h_mesh.obj" "$dir/object_mesh.obj" "$dir/obj_pcd_h_align.obj" \
      --color "#ffffff" "#00ff00" "#ff3030" --label human "ground truth" "input (perturbed)" > /dev/null
  after=("$dir/h_mesh.obj" "$dir/object_mesh.obj")
  colors=("#ffffff" "#00ff00")
  labels=(human "ground truth")
  if [ -f "$out/meshes/$name/obj_coarse.obj" ]; then
    after+=("$out/meshes/$name/obj_coarse.obj"); colors+=("#ffd000"); labels+=(coarse)
  fi
  opt_mesh="$out/optimize/$name/object_optimized.obj"
  if [ -f "$opt_mesh" ]; then after+=("$opt_mesh"); colors+=("#30a0ff"); labels+=(optimized); fi
  run "$bin/hoi-synth/hoi-synth" overlay "$dir" "$report/overlays/${safe}_after.png" \
      --mesh "${after[@]}" --color "${colors[@]}" --label "${labels[@]}" > /dev/null
  overlay_md+="| \`$name\` | ![before](overlays/${safe}_before.png) | ![after](overlays/${safe}_after.png) |"$'\n'
  n=$((n + 1))
done

t_total=$(( $(date +%s) - t_start ))
{
  echo "# hoikit demo report"
  echo
  echo "Generated by \`$cmdline\` (count $count, seed $seed, camera $camera, profile $profile) on $(date -u +%Y-%m-%dT%H:%M:%SZ)."
  echo
  echo "| step | seconds |"
  echo "|---|---|"
  echo "| build | $(( t_built - t_start )) |"
  echo "| hoi-synth ($count samples) | $t_synth |"
  echo "| hoi-store init + import | $t_import |"
  echo "| hoi-coarse | $t_coarse |"
  if [ -n "$t_optimize" ]; then echo "| hoi-optimize | $t_optimize |"; fi
  echo "| hoi-eval | $t_eval |"
  if [ -n "$t_ablation" ]; then echo "| ablation (every preset) | $t_ablation |"; fi
  echo "| total | $t_total |"
  echo
  echo "Stages: \`ground_truth\` against itself (must be all zeros), \`input\` = the perturbed coarse pose hoi-synth wrote (obj_pcd_h_align.obj: translation 5–30 cm,"
  echo "rotation ≤ 25°, scale ±25 %), \`coarse\` = hoi-coarse (Algorithm 1, docs/coarse.md),"
  echo "\`optimized\` = hoi-optimize, all against \`ground_truth\` (object_mesh.obj)."
  echo
  echo "$optimize_note"
  echo
  echo "## Metrics (hoi-eval)"
  echo
  echo "$table"
  echo
  echo "## Optimizer presets (the paper's Tables 1 and 2 in form)"
  echo
  if [ "$ablation" = 1 ]; then
    echo "$ablation_md"
  else
    echo "Not run: \`bash scripts/demo.sh --ablation\` adds every preset on these samples (about 5 more"
    echo "minutes for 20 samples); the last measured table is in docs/optimizer.md."
  fi
  echo
  echo "## Overlays"
  echo
  echo "Before: human (white), ground truth (green), perturbed input (red). After: coarse (yellow), optimized (blue)."
  echo
  echo "| sample | before | after |"
  echo "|---|---|---|"
  printf "%s" "$overlay_md"
  echo
  echo "Files: dataset/ (generated samples), store.hoidb, eval/ (per-sample JSON/CSV, summary.json), demo.log."
} > "$report/README.md"

echo
echo "$table"
echo
stamp "done in ${t_total}s. Report: $report/README.md"
