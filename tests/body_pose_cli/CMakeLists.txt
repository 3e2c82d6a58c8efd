# End to end: hoi-synth → hoi-store import → hoi-optimize with --smplx-model (body-pose
# corrections on the synthetic mannequin) against the fixed human.
hoi_add_test(hoi_body_pose_cli_tests SOURCES body_pose_cli_test.cc
             DEPS hoi::store hoi::body hoi::metrics hoi::mesh hoi::core LABELS e2e)
target_compile_definitions(hoi_body_pose_cli_tests PRIVATE
  HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
  HOI_OPTIMIZE_EXE="$<TARGET_FILE:hoi-optimize>")
add_dependencies(hoi_body_pose_cli_tests hoi-synth hoi-store hoi-optimize)
