hoi_add_library(body DEPS hoi::core hoi::geometry hoi::mesh)
