# Qt6 widgets shared by hoi-filter and hoi-align: image canvas with mask brush, orbit view of
# offscreen VTK renders, 34-part picker, sample queue with leases, remappable shortcuts.
file(GLOB srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
file(GLOB hdrs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/include/hoi/gui/*.h")
add_library(hoi_gui ${srcs} ${hdrs})
add_library(hoi::gui ALIAS hoi_gui)
set_target_properties(hoi_gui PROPERTIES AUTOMOC ON)
target_include_directories(hoi_gui PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(hoi_gui PUBLIC hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera
                      hoi::body hoi::store hoi::render Qt6::Widgets ${OpenCV_LIBS}
                      PRIVATE ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi_gui MODULES ${VTK_LIBRARIES})
hoi_set_warnings(hoi_gui)
