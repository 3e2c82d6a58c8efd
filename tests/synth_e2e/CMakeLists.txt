# End to end: hoi-synth → hoi-store import → hoi-coarse, and CLI determinism.
hoi_add_test(synth_e2e_tests SOURCES synth_e2e_test.cc DEPS hoi::store hoi::mesh hoi::core SQLite::SQLite3 LABELS e2e)
target_compile_definitions(synth_e2e_tests PRIVATE
  HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
  HOI_COARSE_EXE="$<TARGET_FILE:hoi-coarse>")
add_dependencies(synth_e2e_tests hoi-synth hoi-store hoi-coarse)
