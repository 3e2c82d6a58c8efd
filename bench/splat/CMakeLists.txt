hoi_add_bench(bench_splat SOURCES splat_bench.cc DEPS hoi::splat hoi::core)
