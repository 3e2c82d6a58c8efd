#!/usr/bin/env bash
# The scale benchmark of issue 20 end to end: builds a store of N samples (bench_scale make:
# sheep replicas, distinct by content, and synthetic ones in the ratio 2,200 : 300), then
# measures what grows with the store's size:
#   - the apps: first usable window, next sample, five queued PageDowns, background scoring
#     (bench_scale gui, twice: the second launch is what a restart or a second annotator pays);
#   - re-import of the unchanged dataset (hoi-store import, wall time);
#   - hoi-eval's end phase: bench/metrics/bench_eval_end_phase when built.
#   bash bench/scale/run.sh OUT_DIR N [BUILD_DIR]
# Needs xvfb-run and the shared sheep sample; prints one line per figure.
set -euo pipefail
out=${1:?OUT_DIR}; n=${2:?N}
here=$(cd "$(dirname "$0")/../.." && pwd)
build=${3:-$here/build/release}
real=$((n * 22 / 25)); synth=$((n - real))
"$build/bench/scale/bench_scale" make "$out" --real "$real" --synth "$synth"
gui() { xvfb-run -a -s "-screen 0 1600x1000x24" "$build/bench/scale/bench_scale" gui "$out/store.hoidb" --next 5 | grep figure; }
echo "# first launch"; gui
echo "# second launch"; gui
start=$(date +%s.%N)
"$build/apps/hoi-store/hoi-store" import "$out/store.hoidb" "$out/dataset" > /dev/null
echo "{\"figure\": \"reimport_unchanged_s\", \"s\": $(echo "$(date +%s.%N) - $start" | bc)}"
