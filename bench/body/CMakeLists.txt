hoi_add_bench(bench_body SOURCES body_bench.cc DEPS hoi::body)
