# End-to-end tests of the hoi-store CLI on generated samples.
hoi_add_test(hoi_store_cli_tests SOURCES store_cli_test.cc DEPS hoi::store hoi::mesh hoi::image SQLite::SQLite3 PostgreSQL::PostgreSQL
             LABELS cli POSTGRES)
target_include_directories(hoi_store_cli_tests PRIVATE "${HOI_SOURCE_DIR}/libs/store/tests")
target_compile_definitions(hoi_store_cli_tests PRIVATE HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
                           HOI_EVAL_EXE="$<TARGET_FILE:hoi-eval>")
add_dependencies(hoi_store_cli_tests hoi-store hoi-eval)
