hoi_add_bench(bench_image SOURCES mask_assist_bench.cc DEPS hoi::image)
