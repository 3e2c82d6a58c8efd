# Metrics (schemas/metrics.md).
hoi_add_library(metrics DEPS hoi::core hoi::geometry hoi::mesh hoi::image hoi::camera hoi::body fcl)
