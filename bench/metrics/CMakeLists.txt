if(TARGET hoi::metrics)
  hoi_add_bench(bench_metrics SOURCES metrics_bench.cc DEPS hoi::metrics)
endif()
