# GUI latency benchmarks (need an X server: run under xvfb-run).
# hoi-align: update latency of the alignment window (bench/gui/align_bench.cc).
hoi_add_bench(bench_align SOURCES align_bench.cc DEPS hoi_align_app hoi::synth hoi::store Qt6::Widgets ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS bench_align MODULES ${VTK_LIBRARIES})
# hoi-filter: brush-stroke paint, six-view render, picker hover and click (bench/gui/filter_bench.cc).
hoi_add_bench(bench_filter SOURCES filter_bench.cc
              DEPS hoi_filter_app hoi::gui hoi::render hoi::store hoi::body hoi::mesh hoi::image Qt6::Widgets
                   Qt6::Test ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS bench_filter MODULES ${VTK_LIBRARIES})
