# Installation, Debian package and CMake-package consumer tests. Each installs the build into
# its own temporary folder outside the source tree and runs the installed tools in a private
# mount namespace where the source tree (and with it build/) is hidden under an empty tmpfs,
# so nothing can be read from there. They need root for that (CI runs as root; skipped with a
# message, exit code 77, otherwise).
set(_hoi_install_env "HOI_TESTDATA=;HOI_RESOURCE_DIR=")
add_test(NAME hoi_install_tree
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh" "${CMAKE_BINARY_DIR}" "${HOI_SOURCE_DIR}"
                 "${PROJECT_VERSION}")
add_test(NAME hoi_consumer_project
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh" "${CMAKE_BINARY_DIR}" "${HOI_SOURCE_DIR}")
add_test(NAME hoi_package_deb
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh" "${CMAKE_BINARY_DIR}" "${HOI_SOURCE_DIR}"
                 "${PROJECT_VERSION}")
set_tests_properties(hoi_install_tree hoi_consumer_project hoi_package_deb PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS install ENVIRONMENT "${_hoi_install_env}")
# cpack and dpkg are heavy on the disk; the consumer compiles: keep them apart.
set_tests_properties(hoi_package_deb hoi_consumer_project PROPERTIES RESOURCE_LOCK hoi_install_heavy)
