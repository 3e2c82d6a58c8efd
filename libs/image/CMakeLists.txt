hoi_add_library(image PUBLIC_DEPS hoi::core ${OpenCV_LIBS})
