hoi_add_library(geometry PUBLIC_DEPS hoi::core Eigen3::Eigen PRIVATE_DEPS nanoflann::nanoflann TEST_DEPS hoi::mesh)
