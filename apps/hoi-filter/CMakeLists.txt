# hoi-filter: the filtering app. The window lives in a library so the GUI tests drive it.
add_library(hoi_filter_app STATIC filter_window.cc filter_window.h)
set_target_properties(hoi_filter_app PROPERTIES AUTOMOC ON)
target_include_directories(hoi_filter_app PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(hoi_filter_app PUBLIC hoi::gui hoi::store hoi::body hoi::camera hoi::render Qt6::Widgets)
hoi_set_warnings(hoi_filter_app)
hoi_add_app(hoi-filter SUMMARY "check coarse reconstructions, edit object masks, pick contact parts" SOURCES main.cc DEPS hoi_filter_app CLI11::CLI11 ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi-filter MODULES ${VTK_LIBRARIES})
