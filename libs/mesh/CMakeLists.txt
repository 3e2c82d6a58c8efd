hoi_add_library(mesh DEPS hoi::core hoi::geometry TEST_DEPS assimp::assimp)
