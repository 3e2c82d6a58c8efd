hoi_add_bench(bench_synth SOURCES synth_bench.cc DEPS hoi::synth hoi::coarse hoi::body)
