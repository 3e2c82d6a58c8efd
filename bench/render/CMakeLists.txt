# Offscreen VTK render latency (needs an X server: run under xvfb-run).
hoi_add_bench(bench_render SOURCES render_bench.cc DEPS hoi::render hoi::mesh ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS bench_render MODULES ${VTK_LIBRARIES})
