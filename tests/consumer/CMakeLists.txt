# A project outside hoikit that uses the installed CMake package (tests/install/consumer_test.sh
# builds it against a temporary prefix). Not part of hoikit's own build.
cmake_minimum_required(VERSION 3.25)
project(hoi_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(hoikit 0.1 CONFIG REQUIRED)
message(STATUS "hoikit ${hoikit_VERSION} from ${hoikit_DIR}")
if(NOT EXISTS "${hoikit_RESOURCE_DIR}/body_parts.json")
  message(FATAL_ERROR "hoikit_RESOURCE_DIR (${hoikit_RESOURCE_DIR}) has no body_parts.json")
endif()

add_executable(hoi_consumer main.cc)
target_link_libraries(hoi_consumer PRIVATE hoi::metrics hoi::mesh hoi::store)
