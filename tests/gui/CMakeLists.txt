# GUI tests (QtTest) driving the real hoi-filter / hoi-align windows on stores made in code.
# They run under xvfb-run (Qt xcb + VTK offscreen through GLX need an X server).

function(hoi_add_gui_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES} gui_fixture.cc gui_fixture.h)
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}" "${HOI_SOURCE_DIR}/libs/testing/include")
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} hoi::store hoi::camera hoi::body hoi::image Qt6::Test
                        Qt6::Widgets ${VTK_LIBRARIES})
  target_compile_definitions(${name} PRIVATE HOI_BINARY_DIR="${CMAKE_BINARY_DIR}"
                             HOI_SOURCE_DIR="${HOI_SOURCE_DIR}" HOI_TESTDATA_DIR="${HOI_SHARED_TESTDATA}")
  vtk_module_autoinit(TARGETS ${name} MODULES ${VTK_LIBRARIES})
  hoi_set_warnings(${name})
  hoi_add_xvfb_test(${name} TIMEOUT 600 LABELS gui
                    ENVIRONMENT "QT_QPA_PLATFORM=xcb;HOI_BINARY_DIR=${CMAKE_BINARY_DIR}")
endfunction()

hoi_add_gui_test(hoi_gui_filter_tests SOURCES filter_app_test.cc DEPS hoi_filter_app)
hoi_add_gui_test(hoi_gui_align_tests SOURCES align_app_test.cc DEPS hoi_align_app)
hoi_add_gui_test(hoi_gui_filter_tools_tests SOURCES filter_tools_test.cc DEPS hoi_filter_app hoi_align_app)
hoi_add_gui_test(hoi_gui_filter_versions_tests SOURCES filter_versions_test.cc DEPS hoi_filter_app)
hoi_add_gui_test(hoi_gui_team_tests SOURCES team_test.cc DEPS hoi_filter_app hoi_align_app)
# hoi-align and hoi-filter on a PostgreSQL store whose server stalls: the test starts its own
# throw-away cluster (hoi/testing/postgres.h; skips with the reason where the server binaries are
# absent).
hoi_add_gui_test(hoi_gui_server_tests SOURCES server_test.cc DEPS hoi_align_app hoi_filter_app PostgreSQL::PostgreSQL)
hoi_add_gui_test(hoi_gui_align_refine_tests SOURCES align_refine_test.cc DEPS hoi_align_app)
# The window geometry on a 1280×720 screen at QT_SCALE_FACTOR 1 and 2 (one source, two builds).
hoi_add_gui_test(hoi_gui_align_geometry_tests SOURCES align_geometry_test.cc DEPS hoi_align_app)
target_compile_definitions(hoi_gui_align_geometry_tests PRIVATE HOI_TEST_SCALE_FACTOR=1)
hoi_add_gui_test(hoi_gui_align_scale2_tests SOURCES align_geometry_test.cc DEPS hoi_align_app)
target_compile_definitions(hoi_gui_align_scale2_tests PRIVATE HOI_TEST_SCALE_FACTOR=2)
