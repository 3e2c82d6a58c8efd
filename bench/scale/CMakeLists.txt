# The scale benchmark of issue 20: a large store built quickly (replicated real-size sheep
# samples, distinct by content, plus synthetic ones) and the figures that grow with its size.
hoi_add_bench(bench_scale SOURCES scale_bench.cc
              DEPS hoi_align_app hoi_filter_app hoi::synth hoi::store Qt6::Widgets Qt6::Test ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS bench_scale MODULES ${VTK_LIBRARIES})
