# Metrics (docs/metrics.md).
hoi_add_library(metrics PUBLIC_DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body PRIVATE_DEPS fcl)
