if(TARGET hoi::metrics)
  hoi_add_bench(bench_metrics SOURCES metrics_bench.cc DEPS hoi::metrics)
endif()
if(TARGET hoi::metrics AND TARGET hoi::store)
  # A plain executable (not Google Benchmark): one run, old and new ways side by side.
  add_executable(bench_eval_end_phase eval_end_phase_bench.cc)
  target_link_libraries(bench_eval_end_phase PRIVATE hoi::metrics hoi::store SQLite::SQLite3)
endif()
