# End-to-end tests of hoi-eval on stores built in the test (and on the sheep sample when the
# shared test data is present).
hoi_add_test(hoi_eval_cli_tests SOURCES eval_cli_test.cc predictions_cli_test.cc
             DEPS hoi::store hoi::metrics hoi::body hoi::mesh hoi::image hoi::camera)
add_dependencies(hoi_eval_cli_tests hoi-eval)
target_compile_definitions(hoi_eval_cli_tests PRIVATE HOI_EVAL_BINARY="$<TARGET_FILE:hoi-eval>")
