hoi_add_library(camera PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image)
