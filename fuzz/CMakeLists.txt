# libFuzzer targets (preset `asan`: clang-14, -fsanitize=fuzzer-no-link,address,undefined on
# everything, -fsanitize=fuzzer on these executables). Run with scripts/fuzz.sh TARGET SECONDS.
function(hoi_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
hoi_add_fuzzer(fuzz_npz hoi::core)
hoi_add_fuzzer(fuzz_obj hoi::mesh)
hoi_add_fuzzer(fuzz_obj_pack hoi::mesh)
hoi_add_fuzzer(fuzz_ply hoi::mesh)
hoi_add_fuzzer(fuzz_mask hoi::image)
hoi_add_fuzzer(fuzz_json hoi::body hoi::camera)
