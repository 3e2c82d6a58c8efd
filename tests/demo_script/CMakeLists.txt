# The README's main command (scripts/demo.sh) end to end on the binaries of this build, small:
# 2 samples, short optimizer runs, every preset (--ablation); check_demo.sh checks the report.
add_test(NAME demo_script
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_demo.sh ${CMAKE_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/demo_out)
set_tests_properties(demo_script PROPERTIES TIMEOUT 600 LABELS e2e)
