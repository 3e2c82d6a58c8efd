hoi_add_library(splat DEPS hoi::core hoi::geometry hoi::camera ${OpenCV_LIBS})
