# VTK offscreen renders (six views, novel views) into RGB images. Needs an X server at run
# time (Debian's VTK renders through GLX): tests run under xvfb-run.
file(GLOB srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
add_library(hoi_render ${srcs})
add_library(hoi::render ALIAS hoi_render)
target_include_directories(hoi_render PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hoi_render PUBLIC hoi::core hoi::geometry hoi::mesh hoi::camera ${OpenCV_LIBS}
                      PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi_render MODULES ${VTK_LIBRARIES})
hoi_set_warnings(hoi_render)
if(HOI_BUILD_TESTS)
  # GoogleTest binary run under xvfb-run (VTK needs an X server even for offscreen renders).
  add_executable(hoi_render_tests tests/render_test.cc)
  target_link_libraries(hoi_render_tests PRIVATE hoi_render GTest::gtest GTest::gtest_main)
  target_compile_definitions(hoi_render_tests PRIVATE HOI_TESTDATA_DIR="${HOI_SHARED_TESTDATA}"
                             HOI_SOURCE_DIR="${HOI_SOURCE_DIR}" HOI_BINARY_DIR="${CMAKE_BINARY_DIR}")
  hoi_set_warnings(hoi_render_tests)
  hoi_add_xvfb_test(hoi_render_tests TIMEOUT 300)
endif()
