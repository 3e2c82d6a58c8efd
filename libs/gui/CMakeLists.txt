# Qt6 widgets shared by hoi-filter and hoi-align: image canvas with mask brush, orbit view of
# offscreen VTK renders, 34-part picker, sample queue with leases, remappable shortcuts.
hoi_add_library(gui INTERNAL QT PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body hoi::store
                hoi::render Qt6::Widgets ${OpenCV_LIBS} PRIVATE_DEPS ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi_gui MODULES ${VTK_LIBRARIES})
