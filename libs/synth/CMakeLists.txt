# Synthetic HOI scenes with ground truth (docs/synth.md).
hoi_add_library(synth PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body ${OpenCV_LIBS})
