hoi_add_library(camera DEPS hoi::core hoi::geometry hoi::mesh hoi::image)
