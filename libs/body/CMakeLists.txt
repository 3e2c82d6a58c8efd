hoi_add_library(body PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh)
