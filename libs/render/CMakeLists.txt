# VTK offscreen renders (six views, novel views) into RGB images. Needs an X server at run
# time (Debian's VTK renders through GLX): tests run under xvfb-run.
hoi_add_library(render INTERNAL XVFB_TESTS PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::camera ${OpenCV_LIBS}
                PRIVATE_DEPS ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS hoi_render MODULES ${VTK_LIBRARIES})
