# End to end: the re-reconstruction loop (hoi-store export-recon → an external image-to-3D tool,
# played by the test → hoi-store import-object --coarse → hoi-coarse --stale → hoi-eval).
hoi_add_test(recon_e2e_tests SOURCES recon_e2e_test.cc DEPS hoi::store hoi::mesh hoi::image hoi::core LABELS e2e)
target_compile_definitions(recon_e2e_tests PRIVATE
  HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
  HOI_COARSE_EXE="$<TARGET_FILE:hoi-coarse>" HOI_EVAL_EXE="$<TARGET_FILE:hoi-eval>")
add_dependencies(recon_e2e_tests hoi-synth hoi-store hoi-coarse hoi-eval)
