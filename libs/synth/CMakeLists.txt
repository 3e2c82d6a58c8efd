# Synthetic HOI scenes (needs body and camera; skipped while those modules are absent).
if(TARGET hoi::body AND TARGET hoi::camera AND TARGET hoi::image AND TARGET hoi::mesh)
  hoi_add_library(synth DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body
                  ${OpenCV_LIBS})
else()
  message(STATUS "libs/synth skipped: hoi::body / hoi::camera not available yet")
endif()
