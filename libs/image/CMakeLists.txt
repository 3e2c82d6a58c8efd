hoi_add_library(image DEPS hoi::core ${OpenCV_LIBS})
