hoi_add_app(hoi-body SUMMARY "SMPL-X forward pass, body-part maps and the mannequin model" SOURCES main.cc DEPS hoi::body CLI11::CLI11)
if(HOI_BUILD_TESTS)
  add_test(NAME hoi_body_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:hoi-body>
           ${CMAKE_CURRENT_BINARY_DIR}/cli_test_scratch ${HOI_SHARED_TESTDATA})
endif()
