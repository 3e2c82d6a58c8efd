# hoi_add_library(<module> [QT] [XVFB_TESTS] [INTERNAL] [TEST_POSTGRES]
#                 PUBLIC_DEPS <targets...> PRIVATE_DEPS <targets...> TEST_DEPS <targets...>)
#   Builds libs/<module>/src/*.cc into target hoi_<module> (alias hoi::<module>), with the
#   public include dir libs/<module>/include, installs both (component dev, export set
#   hoikitTargets: hoi::<module> for find_package(hoikit)), and adds libs/<module>/tests/*_test.cc as one
#   GoogleTest executable hoi_<module>_tests registered with CTest.
#   PUBLIC_DEPS: what the module's public headers need (their consumers get it too);
#   PRIVATE_DEPS: what only its sources use (a static library still links it, but consumers get
#   neither its include paths nor its definitions). QT: the module's headers are moc'ed (AUTOMOC;
#   they are listed as sources). XVFB_TESTS: the test executable needs an X server (Qt widgets,
#   VTK renders) and runs as one CTest test under its own xvfb-run (hoi_add_xvfb_test).
#   INTERNAL: for the apps only (render, gui): neither installed nor in the exported package.
#   TEST_POSTGRES: the tests get a throw-away PostgreSQL cluster (hoi_add_test POSTGRES).
function(hoi_add_library module)
  cmake_parse_arguments(ARG "QT;XVFB_TESTS;INTERNAL;TEST_POSTGRES" "" "PUBLIC_DEPS;PRIVATE_DEPS;TEST_DEPS" ${ARGN})
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "hoi_add_library(${module}): unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  file(GLOB srcs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc")
  if(NOT srcs)
    message(FATAL_ERROR "hoi_add_library(${module}): no sources in ${CMAKE_CURRENT_SOURCE_DIR}/src")
  endif()
  set(hdrs)
  if(ARG_QT)
    file(GLOB hdrs CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/include/hoi/${module}/*.h")
  endif()
  add_library(hoi_${module} ${srcs} ${hdrs})
  add_library(hoi::${module} ALIAS hoi_${module})
  if(ARG_QT)
    set_target_properties(hoi_${module} PROPERTIES AUTOMOC ON)
  endif()
  target_include_directories(hoi_${module} PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
                                                  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  target_link_libraries(hoi_${module} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  hoi_set_warnings(hoi_${module})
  if(NOT ARG_INTERNAL)
    # Exported as hoi::<module> by find_package(hoikit CONFIG) (cmake/HoiPackaging.cmake).
    set_target_properties(hoi_${module} PROPERTIES EXPORT_NAME ${module})
    install(TARGETS hoi_${module} EXPORT hoikitTargets COMPONENT dev
            ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}" LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}")
    install(DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/include/" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}" COMPONENT dev)
  endif()
  if(HOI_BUILD_TESTS)
    file(GLOB tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cc")
    if(tests)
      set(extra "")
      if(ARG_XVFB_TESTS)
        list(APPEND extra XVFB)
      endif()
      if(ARG_TEST_POSTGRES)
        list(APPEND extra POSTGRES)
      endif()
      hoi_add_test(hoi_${module}_tests SOURCES ${tests} DEPS hoi_${module} ${ARG_TEST_DEPS} ${extra})
    endif()
  endif()
endfunction()

# hoi_add_test(<name> SOURCES <files...> DEPS <targets...> [LABELS <labels...>] [XVFB] [POSTGRES])
#   A GoogleTest executable; every test case becomes one CTest test (XVFB: the whole executable
#   is one CTest test run under its own xvfb-run, hoi_add_xvfb_test). Tests get the compile
#   definitions HOI_TESTDATA_DIR (shared test data), HOI_SOURCE_DIR and HOI_BINARY_DIR, and the
#   header-only test support of libs/testing/include (hoi/testing/*.h). POSTGRES: CTest
#   starts one throw-away PostgreSQL cluster for the executable's tests (a fixture around them:
#   scripts/postgres-test-cluster.sh, state in <build>/test-postgres/<name>; see
#   hoi/testing/postgres.h) and stops it after them.
function(hoi_add_test name)
  cmake_parse_arguments(ARG "XVFB;POSTGRES" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(${name} PRIVATE "${HOI_SOURCE_DIR}/libs/testing/include")
  target_compile_definitions(${name} PRIVATE
    HOI_TESTDATA_DIR="${HOI_SHARED_TESTDATA}" HOI_SOURCE_DIR="${HOI_SOURCE_DIR}"
    HOI_BINARY_DIR="${CMAKE_BINARY_DIR}")
  hoi_set_warnings(${name})
  # GCC 12's -Wrestrict fires falsely inside libstdc++'s string copies once test helpers are
  # inlined at -O3 (GCC bug 105651; e.g. a literal assigned to a std::string member): off for
  # test executables, kept for the libraries and tools.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${name} PRIVATE -Wno-restrict)
  endif()
  if(ARG_XVFB)
    hoi_add_xvfb_test(${name} TIMEOUT 300 LABELS ${ARG_LABELS})
    return()
  endif()
  include(GoogleTest)
  # gtest_discover_tests flattens PROPERTIES into one list of name/value pairs, so an empty
  # value or a value holding a ';' shifts every pair after it (an empty LABELS once swallowed
  # FIXTURES_REQUIRED, and the PostgreSQL fixture's stop ran while its tests still ran): only
  # single, non-empty values here. The tests take their paths from compile definitions.
  set(props "")
  if(ARG_LABELS)
    list(LENGTH ARG_LABELS n_labels)
    if(NOT n_labels EQUAL 1)
      message(FATAL_ERROR "hoi_add_test(${name}): one label at most (${ARG_LABELS})")
    endif()
    list(APPEND props LABELS ${ARG_LABELS})
  endif()
  if(ARG_POSTGRES)
    set(state "${CMAKE_BINARY_DIR}/test-postgres/${name}")
    set(script "${HOI_SOURCE_DIR}/scripts/postgres-test-cluster.sh")
    add_test(NAME ${name}_postgres_start COMMAND bash "${script}" start "${state}")
    add_test(NAME ${name}_postgres_stop COMMAND bash "${script}" stop "${state}")
    set_tests_properties(${name}_postgres_start PROPERTIES FIXTURES_SETUP ${name}_postgres)
    set_tests_properties(${name}_postgres_stop PROPERTIES FIXTURES_CLEANUP ${name}_postgres)
    list(APPEND props FIXTURES_REQUIRED ${name}_postgres)
  endif()
  if(props)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# hoi_add_xvfb_test(<target> [TIMEOUT <s>] [LABELS <labels...>] [ENVIRONMENT <k=v...>])
#   One CTest test that runs the executable <target> under its own xvfb-run (GUI and VTK code
#   needs an X server). -noreset: without it Xvfb resets when the last client disconnects, and a
#   window opened during the reset gets "bad X server connection" (22 of 40 runs of
#   hoi_render_tests failed that way on a loaded 2-core machine, 0 of 40 with it). Each test
#   starts its search for a free display at its own number, so tests run at once do not race for
#   the same one.
set_property(GLOBAL PROPERTY HOI_XVFB_NEXT_DISPLAY 100)
function(hoi_add_xvfb_test target)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LABELS;ENVIRONMENT" ${ARGN})
  get_property(display GLOBAL PROPERTY HOI_XVFB_NEXT_DISPLAY)
  math(EXPR next "${display} + 10")
  set_property(GLOBAL PROPERTY HOI_XVFB_NEXT_DISPLAY ${next})
  add_test(NAME ${target}
           COMMAND xvfb-run -a -n ${display} -s "-screen 0 1600x1000x24 -noreset" $<TARGET_FILE:${target}>)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  set_tests_properties(${target} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  if(ARG_LABELS)
    set_tests_properties(${target} PROPERTIES LABELS "${ARG_LABELS}")
  endif()
  if(ARG_ENVIRONMENT)
    set_tests_properties(${target} PROPERTIES ENVIRONMENT "${ARG_ENVIRONMENT}")
  endif()
endfunction()

# hoi_add_app(<name> SUMMARY <one line> SOURCES <files...> DEPS <targets...>)
#   An executable installed to bin/, with a man page share/man/man1/<name>.1 made from its
#   --help by help2man (NAME section: "<name> - <summary>"; skipped with a message when
#   help2man is missing: scripts/setup.sh installs it).
find_program(HOI_HELP2MAN help2man)
function(hoi_add_app name)
  cmake_parse_arguments(ARG "" "SUMMARY" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  hoi_set_warnings(${name})
  install(TARGETS ${name} RUNTIME DESTINATION "${CMAKE_INSTALL_BINDIR}")
  if(NOT HOI_HELP2MAN)
    message(STATUS "${name}: help2man not found; no man page")
    return()
  endif()
  if(NOT ARG_SUMMARY)
    set(ARG_SUMMARY "a hoikit tool")
  endif()
  set(man "${CMAKE_BINARY_DIR}/man/${name}.1")
  # --version-string: the page carries the release, not the build tree's git state or paths.
  # gzip -n: no name or time stamp, so the same --help gives the same bytes.
  add_custom_command(OUTPUT "${man}.gz"
    COMMAND "${CMAKE_COMMAND}" -E make_directory "${CMAKE_BINARY_DIR}/man"
    COMMAND "${HOI_HELP2MAN}" --no-info --section 1 --source hoikit --manual "hoikit manual"
            --version-string "${PROJECT_VERSION}" --name "${ARG_SUMMARY}" --output "${man}" $<TARGET_FILE:${name}>
    COMMAND gzip -n -9 -f "${man}"
    DEPENDS ${name} COMMENT "man page ${name}.1 (help2man)" VERBATIM)
  add_custom_target(${name}_man ALL DEPENDS "${man}.gz")
  install(FILES "${man}.gz" DESTINATION "${CMAKE_INSTALL_MANDIR}/man1")
endfunction()

# hoi_add_bench(<name> SOURCES <files...> DEPS <targets...>)
#   A Google Benchmark executable under bench/ (not run by the tests).
function(hoi_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE HOI_TESTDATA_DIR="${HOI_SHARED_TESTDATA}")
  hoi_set_warnings(${name})
endfunction()

# One warning set for every target of ours; HOI_WERROR (on in CI) makes them errors. Third-party
# headers come in as system headers, so their warnings never count.
option(HOI_WERROR "Treat compiler warnings in hoikit's own code as errors" OFF)
function(hoi_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  if(HOI_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
