hoi_add_library(geometry DEPS hoi::core Eigen3::Eigen nanoflann::nanoflann TEST_DEPS hoi::mesh)
