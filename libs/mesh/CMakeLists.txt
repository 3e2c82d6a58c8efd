# assimp only in a test: it documents why hoikit reads OBJ/PLY itself (src/obj_io.cc).
hoi_add_library(mesh PUBLIC_DEPS hoi::core hoi::geometry TEST_DEPS assimp::assimp)
