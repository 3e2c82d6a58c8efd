# Depth-based coarse alignment (Open3DHOI Algorithm 1); needs the camera rasterizer.
if(TARGET hoi::camera AND TARGET hoi::mesh)
  set(_coarse_test_deps)
  if(TARGET hoi::synth)
    set(_coarse_test_deps hoi::synth hoi::body)
  endif()
  hoi_add_library(coarse DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera ${OpenCV_LIBS}
                  TEST_DEPS ${_coarse_test_deps})
else()
  message(STATUS "libs/coarse skipped: hoi::camera not available yet")
endif()
