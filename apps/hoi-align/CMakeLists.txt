# hoi-align: the alignment app. The window lives in a library so the GUI tests drive it.
add_library(hoi_align_app STATIC align_window.cc align_window.h)
set_target_properties(hoi_align_app PROPERTIES AUTOMOC ON)
target_include_directories(hoi_align_app PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(hoi_align_app PUBLIC hoi::gui hoi::metrics hoi::splat hoi::store hoi::body hoi::camera hoi::render
                      Qt6::Widgets)
hoi_set_warnings(hoi_align_app)
hoi_add_app(hoi-align SUMMARY "align object meshes to the photo and save fine poses" SOURCES main.cc DEPS hoi_align_app CLI11::CLI11 ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi-align MODULES ${VTK_LIBRARIES})
