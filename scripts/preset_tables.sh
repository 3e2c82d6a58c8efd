#!/usr/bin/env bash
# The optimizer's ablation tables (Open3DHOI Tables 1 and 2 in form) on synthetic data:
#   hoi-synth (N samples) → hoi-store init/import → hoi-coarse → hoi-optimize once per preset
#   (each into its own stage opt_<preset>, so one store holds all of them) → hoi-eval of coarse
#   and every opt_<preset> against ground_truth → a Markdown table of medians (object scale,
#   translation, rotation, Co², collision, contact, object IoU) and, per preset, on how many
#   samples it improves on its input (coarse) in translation and in Co². Translation is also
#   split along the viewing ray through the true centroid (depth) and across it (image plane).
#
# Usage: bash scripts/preset_tables.sh [--count N] [--seed S] [--camera osx|ordinary]
#            [--profile ideal|realistic] [--realistic NAME=VALUE]...
#            [--presets "gs-only full full:predicted ..."] [--contact-noise P] [--jobs J]
#            [--out DIR] [--set key=value]... [--eval-only]
#   --count N     samples (default 20)          --seed S   hoi-synth seed (default 1)
#   --profile     hoi-synth's input profile (default ideal; docs/synth.md); --realistic
#                 NAME=VALUE changes one realistic perturbation size (repeatable)
#   --presets     default: gs-only gs+depth gs+colli gs+depth+colli full silhouette; an entry
#                 PRESET:SOURCE also sets hoi_loss.contact.source (auto, annotated, predicted,
#                 both) and writes stage opt_PRESET_SOURCE
#   --contact-noise P  hoi-synth's annotator noise (the optimizer then sees the noisy parts;
#                 the evaluation always uses the true ones, hoi-eval --contact-annotator hoi-synth)
#   --jobs J      samples optimised in parallel (default 1; hoi-optimize splits the cores)
#   --out DIR     default preset_tables_out (kept: re-running resumes finished presets/samples)
#   --set k=v     passed to every hoi-optimize (e.g. --set iterations.stage1=50)
#   --eval-only   run no hoi-optimize: evaluate and tabulate the stages DIR's store already
#                 holds for --presets (e.g. presets optimised by separate calls into one DIR)
# Binaries: $HOI_BUILD_DIR/apps (default build/release/apps); build them first, e.g.
#   cmake --build --preset release --target hoi-synth hoi-store hoi-coarse hoi-optimize hoi-eval
# Writes DIR/tables.md (also printed) and DIR/eval/ (hoi-eval's per-sample CSV/JSON).
# Cost: one hoi-optimize per sample and preset (160 iterations, three renders each).
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"

count=20 seed=1 camera=osx out=preset_tables_out jobs=1 noise=0 profile=ideal
realistic=()
presets="gs-only gs+depth gs+colli gs+depth+colli full silhouette"
sets=() eval_only=0
while [ $# -gt 0 ]; do
  case "$1" in
    --count) count="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --camera) camera="$2"; shift 2 ;;
    --profile) profile="$2"; shift 2 ;;
    --realistic) realistic+=(--realistic "$2"); shift 2 ;;
    --presets) presets="$2"; shift 2 ;;
    --contact-noise) noise="$2"; shift 2 ;;
    --jobs) jobs="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --eval-only) eval_only=1; shift ;;
    -h|--help) sed -n '2,30p' "$0"; exit 0 ;;
    *) echo "preset_tables: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

bin="${HOI_BUILD_DIR:-$root/build/release}/apps"
for t in hoi-synth hoi-store hoi-coarse hoi-optimize hoi-eval; do
  [ -x "$bin/$t/$t" ] || { echo "preset_tables: $bin/$t/$t is missing (build it first)" >&2; exit 1; }
done
mkdir -p "$out"
out="$(cd "$out" && pwd)"
store="$out/store.hoidb"
if [ "$eval_only" = 1 ] && [ ! -f "$store" ]; then
  echo "preset_tables: --eval-only: no store at $store (run without --eval-only first)" >&2
  exit 1
fi
log="$out/preset_tables.log"
t_start=$(date +%s)
stamp() { echo "[preset_tables $(( $(date +%s) - t_start ))s] $*" >&2; }
run() { echo "+ $*" >> "$log"; "$@" 2>> "$log"; }

if [ ! -f "$store" ]; then
  stamp "hoi-synth: $count samples, seed $seed, camera $camera, profile $profile ${realistic[*]}, contact noise $noise"
  rm -rf "$out/dataset"
  run "$bin/hoi-synth/hoi-synth" --out "$out/dataset" --count "$count" --seed "$seed" --camera "$camera" \
      --contact-noise "$noise" --profile "$profile" "${realistic[@]}" > /dev/null
  run "$bin/hoi-store/hoi-store" init "$store" > /dev/null
  run "$bin/hoi-store/hoi-store" import "$store" "$out/dataset" > /dev/null
  stamp "hoi-coarse"
  run "$bin/hoi-coarse/hoi-coarse" "$store" > /dev/null
fi

methods="coarse"
for entry in $presets; do
  p="${entry%%:*}" stage="opt_$p" source_set=()
  if [ "$entry" != "$p" ]; then
    stage="opt_${p}_${entry#*:}"
    source_set=(--set "hoi_loss.contact.source=${entry#*:}")
  fi
  methods="$methods,$stage"
  [ "$eval_only" = 1 ] && continue
  stamp "hoi-optimize --preset $p ${source_set[*]} (stage $stage)"
  t0=$(date +%s)
  # Same configuration → the same run continues; finished samples are skipped.
  run "$bin/hoi-optimize/hoi-optimize" "$store" --preset "$p" --stage "$stage" --jobs "$jobs" \
      --part-map "$out/dataset/models/part_map.json" --out "$out/optimize/${stage#opt_}" --log-level warn \
      "${source_set[@]}" "${sets[@]}" > /dev/null ||
    echo "preset_tables: hoi-optimize --preset $p ${source_set[*]} reported failures (see $log)" >&2
  echo "${stage#opt_} $(( $(date +%s) - t0 ))" >> "$out/seconds.txt"
done

stamp "hoi-eval: $methods"
run "$bin/hoi-eval/hoi-eval" "$store" --methods "$methods" --reference ground_truth --out "$out/eval" \
    --contact-annotator hoi-synth --no-record > /dev/null

# Medians per method and per-sample comparisons with coarse, from eval/samples.csv (columns
# found by name in its header).
awk -F, -v methods="$methods" -v count="$count" -v seed="$seed" -v noise="$noise" -v profile="$profile" '
  function median(arr, n,   i, j, t) {
    if (n == 0) return "";
    for (i = 2; i <= n; ++i) { t = arr[i]; j = i - 1; while (j >= 1 && arr[j] > t) { arr[j + 1] = arr[j]; --j } arr[j + 1] = t }
    return (n % 2) ? arr[(n + 1) / 2] : 0.5 * (arr[n / 2] + arr[n / 2 + 1]);
  }
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  $col["translation_cm"] != "" {
    key = $col["method"]; s = $col["sample"]; ++n[key];
    sc[key, n[key]] = $col["scale"]; tr[key, n[key]] = $col["translation_cm"];
    ry[key, n[key]] = $col["translation_ray_cm"]; im[key, n[key]] = $col["translation_image_cm"];
    rf[key, n[key]] = $col["rotation_frobenius"]; rd[key, n[key]] = $col["rotation_deg"];
    co[key, n[key]] = $col["co2"]; cl[key, n[key]] = $col["collision"]; ct[key, n[key]] = $col["contact"];
    io[key, n[key]] = $col["iou_object"];
    sum_co[key] += $col["co2"];
    T[key, s] = $col["translation_cm"]; R[key, s] = $col["translation_ray_cm"]; C[key, s] = $col["co2"]; samples[s] = 1;
  }
  END {
    split(methods, m, ",");
    printf "Synthetic set: hoi-synth --count %d --seed %d --profile %s --contact-noise %s; medians over the samples (N), Co² also as the mean; \"better\" = samples where the preset beats its input (coarse); \"Co² < gs-only\" = samples where it beats gs-only.\n\n", count, seed, profile, noise;
    printf "| Method | N | Scale↓ | Translation (cm)↓ | along ray (cm)↓ | across (cm)↓ | Rotation↓ | Rotation (°)↓ | Co²↓ (median) | Co²↓ (mean) | Collision↓ | Contact↓ | IoU object↑ | better transl. | better along ray | better Co² | Co² < gs-only |\n";
    printf "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
    for (i = 1; i in m; ++i) {
      k = m[i]; N = n[k] + 0;
      if (N == 0) { printf "| %s | 0 | | | | | | | | | | | | | | | |\n", k; continue; }
      for (j = 1; j <= N; ++j) { a1[j] = sc[k, j]; a2[j] = tr[k, j]; a3[j] = rf[k, j]; a4[j] = rd[k, j]; a5[j] = co[k, j]; a6[j] = cl[k, j]; a7[j] = ct[k, j]; a8[j] = io[k, j]; a9[j] = ry[k, j]; a10[j] = im[k, j] }
      bt = br = bc = nb = bg = ng = 0;
      for (s in samples) if ((k, s) in T && ("coarse", s) in T) { ++nb; if (T[k, s] < T["coarse", s]) ++bt; if (R[k, s] < R["coarse", s]) ++br; if (C[k, s] < C["coarse", s]) ++bc }
      for (s in samples) if ((k, s) in C && ("opt_gs-only", s) in C) { ++ng; if (C[k, s] < C["opt_gs-only", s]) ++bg }
      name = (k == "coarse") ? "coarse (input)" : substr(k, 5);
      printf "| %s | %d | %.3f | %.2f | %.2f | %.2f | %.3f | %.2f | %.3f | %.3f | %.3f | %.3f | %.3f | %s | %s | %s | %s |\n", name, N,
             median(a1, N), median(a2, N), median(a9, N), median(a10, N), median(a3, N), median(a4, N), median(a5, N), sum_co[k] / N,
             median(a6, N), median(a7, N), median(a8, N),
             (k == "coarse") ? "–" : bt "/" nb, (k == "coarse") ? "–" : br "/" nb, (k == "coarse") ? "–" : bc "/" nb,
             (k == "coarse" || k == "opt_gs-only" || ng == 0) ? "–" : bg "/" ng;
    }
  }' "$out/eval/samples.csv" > "$out/tables.md"
{
  echo
  # seconds.txt gets a line per hoi-optimize call (a resumed call adds what was left).
  echo "Seconds per preset (all samples, summed over the calls): $(awk '{ s[$1] += $2 } END { for (k in s) printf "%s %d;", k, s[k] }' "$out/seconds.txt" 2> /dev/null)"
} >> "$out/tables.md"
cat "$out/tables.md"
stamp "done; tables in $out/tables.md"
