hoi_add_library(splat PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body ${OpenCV_LIBS})
# The rasterizer's per-pixel-lane loops select with masks; GCC if-converts (and so vectorises)
# them only without trapping-math. Results are unchanged (no FP exceptions are used).
set_source_files_properties(src/rasterizer.cc PROPERTIES COMPILE_OPTIONS "-fno-trapping-math")
