# End to end: hoi-synth → hoi-store import → hoi-optimize's contact source rule (annotated rows
# drive the contact term, run-written rows never do; predicted and the missing-part-map paths).
hoi_add_test(hoi_contact_source_cli_tests SOURCES contact_source_cli_test.cc
             DEPS hoi::store hoi::body hoi::core LABELS e2e)
target_compile_definitions(hoi_contact_source_cli_tests PRIVATE
  HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
  HOI_OPTIMIZE_EXE="$<TARGET_FILE:hoi-optimize>")
add_dependencies(hoi_contact_source_cli_tests hoi-synth hoi-store hoi-optimize)
