hoi_add_bench(bench_metrics SOURCES metrics_bench.cc DEPS hoi::metrics)
# A plain executable (not Google Benchmark): one run, old and new ways side by side.
add_executable(bench_eval_end_phase eval_end_phase_bench.cc)
target_link_libraries(bench_eval_end_phase PRIVATE hoi::metrics hoi::store SQLite::SQLite3)
hoi_set_warnings(bench_eval_end_phase)
# hoi-eval at 2,500 samples × 3 methods (issue 16 point 7): the real processes, one run.
add_executable(bench_eval_scale eval_scale_bench.cc)
target_link_libraries(bench_eval_scale PRIVATE hoi::store CLI11::CLI11)
hoi_set_warnings(bench_eval_scale)
add_dependencies(bench_eval_scale hoi-eval hoi-store hoi-synth)
target_compile_definitions(bench_eval_scale PRIVATE HOI_EVAL_BINARY="$<TARGET_FILE:hoi-eval>"
                           HOI_STORE_BINARY="$<TARGET_FILE:hoi-store>" HOI_SYNTH_BINARY="$<TARGET_FILE:hoi-synth>"
                           HOI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
