cmake_minimum_required(VERSION 3.25)
project(hoikit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(HOI_BUILD_TESTS "Build the tests" ON)
option(HOI_BUILD_BENCH "Build the benchmarks" ON)
option(HOI_BUILD_GUI "Build the Qt/VTK apps and libs/render, libs/gui" ON)
option(HOI_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; preset asan)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(GNUInstallDirs)
# Install components: tools (executables, share/hoikit, desktop entries, man pages: the
# `hoikit` package) and dev (libraries, headers, CMake package: `hoikit-dev`).
set(CMAKE_INSTALL_DEFAULT_COMPONENT_NAME tools)
include(HoiHelpers)
include(HoiDependencies)

# Where the shared test data lives (tests skip with a message when it is absent).
set(HOI_SHARED_TESTDATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/testdata" CACHE PATH
    "Folder with shared test data (smplx/, open3dhoi/)")
set(HOI_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")

# Shared resources as the tools read them (hoi::ResourcePath): resources/ and the schemas'
# .sql/.json, staged at every build into <build>/share/hoikit (found from
# build/<preset>/<dir>/<tool> as ../../share/hoikit) and installed to <prefix>/share/hoikit.
set(HOI_INSTALL_RESOURCE_DIR "${CMAKE_INSTALL_DATADIR}/hoikit")
file(GLOB HOI_SCHEMA_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/schemas/*.sql"
     "${CMAKE_CURRENT_SOURCE_DIR}/schemas/*.json")
add_custom_target(hoi_resources
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CMAKE_BINARY_DIR}/share/hoikit/schemas"
  COMMAND "${CMAKE_COMMAND}" -E copy_directory "${CMAKE_CURRENT_SOURCE_DIR}/resources"
          "${CMAKE_BINARY_DIR}/share/hoikit"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different ${HOI_SCHEMA_FILES} "${CMAKE_BINARY_DIR}/share/hoikit/schemas/"
  COMMENT "staging share/hoikit" VERBATIM)
install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/resources/" DESTINATION "${HOI_INSTALL_RESOURCE_DIR}")
install(FILES ${HOI_SCHEMA_FILES} DESTINATION "${HOI_INSTALL_RESOURCE_DIR}/schemas")
file(GLOB HOI_DOCS "${CMAKE_CURRENT_SOURCE_DIR}/docs/*.md")
install(FILES README.md DESIGN.md ${HOI_DOCS} DESTINATION "${CMAKE_INSTALL_DOCDIR}")

if(HOI_BUILD_TESTS)
  enable_testing()
endif()

# What the build builds, listed: a module, app, test folder or bench that fails to configure is
# a configure error, never a smaller build. Modules in dependency order; the Qt/VTK layer
# (render, gui, the two apps, their tests and benches) only with HOI_BUILD_GUI.
set(HOI_LIBS core geometry mesh image camera body store metrics splat synth coarse)
set(HOI_GUI_LIBS render gui)
set(HOI_APPS hoi-body hoi-store hoi-synth hoi-coarse hoi-optimize hoi-eval)
set(HOI_GUI_APPS hoi-filter hoi-align)
set(HOI_TEST_DIRS store_cli eval_cli synth_e2e recon_e2e body_pose_cli contact_source_cli runs_cli demo_script install
    slurm)
set(HOI_GUI_TEST_DIRS gui)
set(HOI_BENCH_DIRS body camera geomesh image metrics splat store synth)
set(HOI_GUI_BENCH_DIRS gui render scale)
if(HOI_BUILD_GUI)
  list(APPEND HOI_LIBS ${HOI_GUI_LIBS})
  list(APPEND HOI_APPS ${HOI_GUI_APPS})
  list(APPEND HOI_TEST_DIRS ${HOI_GUI_TEST_DIRS})
  list(APPEND HOI_BENCH_DIRS ${HOI_GUI_BENCH_DIRS})
endif()
foreach(m IN LISTS HOI_LIBS)
  add_subdirectory(libs/${m})
endforeach()
foreach(app IN LISTS HOI_APPS)
  add_subdirectory(apps/${app})
endforeach()
if(HOI_BUILD_TESTS)
  # tests/consumer is a project of its own, built against the installed package (tests/install).
  foreach(dir IN LISTS HOI_TEST_DIRS)
    add_subdirectory(tests/${dir})
  endforeach()
endif()
if(HOI_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
if(HOI_BUILD_BENCH)
  foreach(dir IN LISTS HOI_BENCH_DIRS)
    add_subdirectory(bench/${dir})
  endforeach()
endif()

include(HoiPackaging)
