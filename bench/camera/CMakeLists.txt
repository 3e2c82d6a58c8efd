hoi_add_bench(bench_camera SOURCES rasterizer_bench.cc DEPS hoi::camera hoi::mesh hoi::image)
