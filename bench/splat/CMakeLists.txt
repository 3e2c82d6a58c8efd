hoi_add_bench(bench_splat SOURCES splat_bench.cc DEPS hoi::splat hoi::core)
hoi_add_bench(bench_hoi_optimize SOURCES optimizer_bench.cc
              DEPS hoi::splat hoi::image hoi::mesh hoi::body hoi::camera hoi::metrics hoi::geometry hoi::core)
