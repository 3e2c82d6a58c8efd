# End to end: hoi-synth → hoi-store import → hoi-coarse, and CLI determinism.
if(TARGET hoi-synth AND TARGET hoi-store AND TARGET hoi-coarse AND TARGET hoi::store)
  hoi_add_test(synth_e2e_tests SOURCES synth_e2e_test.cc DEPS hoi::store hoi::mesh hoi::core LABELS e2e)
  target_compile_definitions(synth_e2e_tests PRIVATE
    HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
    HOI_COARSE_EXE="$<TARGET_FILE:hoi-coarse>")
  add_dependencies(synth_e2e_tests hoi-synth hoi-store hoi-coarse)
else()
  message(STATUS "tests/synth_e2e skipped: needs hoi-synth, hoi-store and hoi-coarse")
endif()
