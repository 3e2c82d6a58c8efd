# Each bench/<topic>/CMakeLists.txt adds its executables with hoi_add_bench().
file(GLOB HOI_BENCH_DIRS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir IN LISTS HOI_BENCH_DIRS)
  if(IS_DIRECTORY "${dir}" AND EXISTS "${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
