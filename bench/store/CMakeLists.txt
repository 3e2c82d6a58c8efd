hoi_add_bench(bench_store SOURCES store_bench.cc DEPS hoi::store hoi::mesh hoi::geometry SQLite::SQLite3)
