cmake_minimum_required(VERSION 3.22)
project(urcam VERSION 0.1.0 LANGUAGES CXX
  DESCRIPTION "CAM trajectory generator for Universal Robots cobots")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(URCAM_WERROR "Treat compiler warnings as errors (CI)" OFF)
option(URCAM_BUILD_TESTS "Build the test suite" ON)
option(URCAM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
include(cmake/urcam_warnings.cmake)

set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

# Where the built-in robot descriptions live: in the source tree while building, under the
# install prefix once installed (see robots::builtin_data_dir for the search order).
set(URCAM_SOURCE_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/robots/data")
set(URCAM_INSTALL_DATA_DIR "${CMAKE_INSTALL_FULL_DATADIR}/urcam/robots")
# The same folder relative to the installed executables (../share/urcam/robots), so that an
# install made with `cmake --install --prefix P` (or moved later) can still find its data.
file(RELATIVE_PATH URCAM_DATA_DIR_FROM_BINDIR "${CMAKE_INSTALL_FULL_BINDIR}"
  "${URCAM_INSTALL_DATA_DIR}")

add_subdirectory(core)
add_subdirectory(robots)
add_subdirectory(solvers)
add_subdirectory(tools)

if(URCAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(URCAM_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# Exported CMake package: find_package(urcam) gives urcam::core, urcam::robots, urcam::solvers.
install(EXPORT urcamTargets NAMESPACE urcam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/urcam)
configure_package_config_file(cmake/urcamConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/urcamConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/urcam)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/urcamConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/urcamConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/urcamConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/urcam)
