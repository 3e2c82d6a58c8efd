hoi_add_library(core PUBLIC_DEPS Eigen3::Eigen fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json Threads::Threads
                PRIVATE_DEPS libzip::zip)

# hoi::Version(): the project version plus `git describe` of the checkout, refreshed at every
# build (cmake/HoiWriteVersion.cmake rewrites the file only when the description changes).
set(hoi_version_cc "${CMAKE_CURRENT_BINARY_DIR}/generated/version_data.cc")
add_custom_target(hoi_version
  COMMAND "${CMAKE_COMMAND}" -DSOURCE_DIR=${HOI_SOURCE_DIR} -DOUTPUT=${hoi_version_cc}
          -DPROJECT_VERSION=${PROJECT_VERSION} -P "${HOI_SOURCE_DIR}/cmake/HoiWriteVersion.cmake"
  BYPRODUCTS "${hoi_version_cc}"
  COMMENT "hoikit version (git describe)" VERBATIM)
target_sources(hoi_core PRIVATE "${hoi_version_cc}")
add_dependencies(hoi_core hoi_version hoi_resources)
