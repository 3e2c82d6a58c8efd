hoi_add_bench(bench_metrics SOURCES metrics_bench.cc DEPS hoi::metrics)
# A plain executable (not Google Benchmark): one run, old and new ways side by side.
add_executable(bench_eval_end_phase eval_end_phase_bench.cc)
target_link_libraries(bench_eval_end_phase PRIVATE hoi::metrics hoi::store SQLite::SQLite3)
hoi_set_warnings(bench_eval_end_phase)
