# The Slurm recipes (scripts/slurm/) end to end on a single-node Slurm started on this machine.
hoi_add_test(hoi_slurm_tests SOURCES slurm_e2e_test.cc DEPS hoi::store PostgreSQL::PostgreSQL LABELS e2e POSTGRES)
target_compile_definitions(hoi_slurm_tests PRIVATE
  HOI_BIN_DIR="${CMAKE_BINARY_DIR}/apps")
add_dependencies(hoi_slurm_tests hoi-store hoi-optimize hoi-synth hoi-coarse hoi-eval)
