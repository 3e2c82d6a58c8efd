# Depth-based coarse alignment (Open3DHOI Algorithm 1, docs/coarse.md); its tests use synthetic scenes.
hoi_add_library(coarse PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera ${OpenCV_LIBS}
                TEST_DEPS hoi::synth hoi::body)
