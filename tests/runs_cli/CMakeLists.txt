# Runs that tell the truth, with the real tools on a small hoi-synth set: the same hoi-optimize
# command started twice at once, a resume with another --jobs, a hoi-eval killed mid-run.
hoi_add_test(hoi_runs_cli_tests SOURCES runs_cli_test.cc DEPS hoi::store hoi::core LABELS e2e)
target_compile_definitions(hoi_runs_cli_tests PRIVATE
  HOI_SYNTH_EXE="$<TARGET_FILE:hoi-synth>" HOI_STORE_EXE="$<TARGET_FILE:hoi-store>"
  HOI_OPTIMIZE_EXE="$<TARGET_FILE:hoi-optimize>" HOI_EVAL_EXE="$<TARGET_FILE:hoi-eval>")
add_dependencies(hoi_runs_cli_tests hoi-synth hoi-store hoi-optimize hoi-eval)
