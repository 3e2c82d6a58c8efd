# Metrics (schemas/metrics.md). Guarded while the modules it builds on are being added, so
# that the tree always configures; the library line itself is the one DESIGN.md prescribes.
set(_hoi_metrics_deps hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body)
set(_hoi_metrics_ready TRUE)
foreach(_t IN LISTS _hoi_metrics_deps)
  if(NOT TARGET ${_t})
    set(_hoi_metrics_ready FALSE)
    message(STATUS "libs/metrics: skipped until ${_t} exists")
  endif()
endforeach()
if(_hoi_metrics_ready)
  hoi_add_library(metrics DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body fcl)
endif()
