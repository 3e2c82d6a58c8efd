# Installation of the CMake package (find_package(hoikit CONFIG), component dev), the desktop
# entries, icons and MIME type (component tools), and CPack's Debian packages:
#   hoikit      executables, share/hoikit, desktop entries, man pages (runtime dependencies
#               from dpkg-shlibdeps)
#   hoikit-dev  static libraries, headers, lib/cmake/hoikit (depends on hoikit and the -dev
#               packages of the libraries' public dependencies)
# scripts/package.sh builds both: `cpack -G DEB` in the build folder.
include(CMakePackageConfigHelpers)

set(HOI_CMAKE_INSTALL_DIR "${CMAKE_INSTALL_LIBDIR}/cmake/hoikit")
install(EXPORT hoikitTargets NAMESPACE hoi:: DESTINATION "${HOI_CMAKE_INSTALL_DIR}" COMPONENT dev)
configure_package_config_file("${CMAKE_CURRENT_LIST_DIR}/hoikitConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/cmake/hoikitConfig.cmake" INSTALL_DESTINATION "${HOI_CMAKE_INSTALL_DIR}"
  PATH_VARS HOI_INSTALL_RESOURCE_DIR)
write_basic_package_version_file("${CMAKE_BINARY_DIR}/cmake/hoikitConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_BINARY_DIR}/cmake/hoikitConfig.cmake" "${CMAKE_BINARY_DIR}/cmake/hoikitConfigVersion.cmake"
        DESTINATION "${HOI_CMAKE_INSTALL_DIR}" COMPONENT dev)

# Desktop menu entries for the Qt apps (started without arguments they ask for a store), their
# icons, and the MIME type of .hoidb stores (so a file manager opens one with them).
if(HOI_BUILD_GUI)
  foreach(app hoi-filter hoi-align)
    install(FILES "${HOI_SOURCE_DIR}/packaging/${app}.desktop" DESTINATION "${CMAKE_INSTALL_DATADIR}/applications")
    install(FILES "${HOI_SOURCE_DIR}/packaging/${app}.svg"
            DESTINATION "${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps")
  endforeach()
  install(FILES "${HOI_SOURCE_DIR}/packaging/hoikit.xml" DESTINATION "${CMAKE_INSTALL_DATADIR}/mime/packages")
endif()

set(CPACK_PACKAGE_NAME hoikit)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_VENDOR "hoikit")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "3D human-object interaction datasets: annotation apps and batch tools")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "hoikit builds and checks 3D human-object interaction datasets over one SQLite annotation store: the Qt "
    "apps hoi-filter and hoi-align, and the command-line tools hoi-store, hoi-synth, hoi-coarse, hoi-optimize, "
    "hoi-eval and hoi-body.")
set(CPACK_PACKAGE_CONTACT "hoikit developers")
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL tools dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_TOOLS_PACKAGE_NAME hoikit)
set(CPACK_DEBIAN_TOOLS_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME hoikit-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
string(CONCAT CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "hoikit (= ${PROJECT_VERSION}), cmake (>= 3.25), libeigen3-dev, libfmt-dev, libspdlog-dev, nlohmann-json3-dev, "
    "libzip-dev, libsqlite3-dev, libfcl-dev, libnanoflann-dev, libopencv-dev")
set(CPACK_COMPONENT_TOOLS_DESCRIPTION "${CPACK_PACKAGE_DESCRIPTION}")
string(CONCAT CPACK_COMPONENT_DEV_DESCRIPTION
    "Static libraries, headers and the CMake package of hoikit: find_package(hoikit CONFIG) gives hoi::core, "
    "hoi::store, hoi::metrics, ...")
include(CPack)
