cmake_minimum_required(VERSION 3.25)
project(limbwave VERSION 0.1.0 DESCRIPTION "GCM wave planner for 2/3-DoF limbs catching moving balls, in a Bullet world"
        LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)   # -std=c++20, so GCC does not contract a*b+c into FMA behind our back
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LIMBWAVE_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
set(LIMBWAVE_SANITIZE "" CACHE STRING "Comma-separated sanitizers for our targets, e.g. address,undefined")
option(LIMBWAVE_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(LIMBWAVE_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(LIMBWAVE_PYTHON "Build the limbwave Python module and the python controller (pybind11, Python 3 dev files, NumPy; skipped when missing)" ON)
option(LIMBWAVE_FUZZ "Build the libFuzzer targets fuzz_* of the input paths (clang; tests/fuzz/README.md)" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# ---- dependencies (Debian 12 packages; scripts/setup.sh installs them) ----
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fcl 0.7 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
# One Bullet precision, chosen through pkg-config so the BT_USE_DOUBLE_PRECISION define always
# matches the libraries (a mismatch links and silently computes garbage). Guarded by a free-fall test.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

# ---- project-wide warning / sanitizer flags, applied to our own targets only ----
add_library(limbwave_flags INTERFACE)
target_compile_options(limbwave_flags INTERFACE -Wall -Wextra -Wpedantic)
if(LIMBWAVE_WERROR)
  target_compile_options(limbwave_flags INTERFACE -Werror)
endif()
if(LIMBWAVE_FUZZ)
  # Coverage instrumentation for our own code; the fuzzer itself links into the fuzz_* targets only.
  target_compile_options(limbwave_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  target_link_options(limbwave_flags INTERFACE -fsanitize=address,undefined)
endif()
if(LIMBWAVE_SANITIZE)
  target_compile_options(limbwave_flags INTERFACE -fsanitize=${LIMBWAVE_SANITIZE} -fno-omit-frame-pointer
                                                  -fno-sanitize-recover=all)
  target_link_options(limbwave_flags INTERFACE -fsanitize=${LIMBWAVE_SANITIZE})
endif()

# Where the build tree puts controller plugins; the host searches here (and the install folder).
set(LIMBWAVE_PLUGIN_BUILD_DIR ${PROJECT_BINARY_DIR}/plugins)
set(LIMBWAVE_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/limbwave/plugins)

add_subdirectory(plugin)
add_subdirectory(sim)

if(LIMBWAVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LIMBWAVE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# ---- install + exported package (and the same package from the build tree) ----
# Two export sets so that a controller plugin needs only the core's dependencies:
# find_package(limbwave COMPONENTS core) (cmake/limbwaveConfig.cmake.in).
set(_cmake_dest ${CMAKE_INSTALL_LIBDIR}/cmake/limbwave)
# The warning flags are private to this build, but the build tree's export names every target its
# static libraries link (as link-only: a consumer gets the sanitizer link options of a sanitizer
# build, never the warning flags).
set_target_properties(limbwave_flags PROPERTIES EXPORT_NAME build_flags)
install(TARGETS limbwave_flags EXPORT limbwaveCoreTargets)
install(EXPORT limbwaveCoreTargets NAMESPACE limbwave:: DESTINATION ${_cmake_dest})
install(EXPORT limbwaveSimTargets NAMESPACE limbwave:: DESTINATION ${_cmake_dest})
set(LIMBWAVE_CONFIG_PLUGIN_DIR "\${PACKAGE_PREFIX_DIR}/${LIMBWAVE_PLUGIN_INSTALL_DIR}")
set(LIMBWAVE_CONFIG_ASSETS_DIR "\${PACKAGE_PREFIX_DIR}/${CMAKE_INSTALL_DATADIR}/limbwave/assets")
configure_package_config_file(cmake/limbwaveConfig.cmake.in ${PROJECT_BINARY_DIR}/cmake-install/limbwaveConfig.cmake
                              INSTALL_DESTINATION ${_cmake_dest})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/limbwaveConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake-install/limbwaveConfig.cmake ${PROJECT_BINARY_DIR}/limbwaveConfigVersion.cmake
              cmake/limbwaveController.cmake
        DESTINATION ${_cmake_dest})
# Build tree: -Dlimbwave_DIR=<build> finds limbwaveConfig.cmake here, the targets in this tree, the
# plugins in <build>/plugins and the assets in the source tree.
export(EXPORT limbwaveCoreTargets NAMESPACE limbwave:: FILE ${PROJECT_BINARY_DIR}/limbwaveCoreTargets.cmake)
export(EXPORT limbwaveSimTargets NAMESPACE limbwave:: FILE ${PROJECT_BINARY_DIR}/limbwaveSimTargets.cmake)
configure_file(cmake/limbwaveController.cmake ${PROJECT_BINARY_DIR}/limbwaveController.cmake COPYONLY)
set(LIMBWAVE_CONFIG_PLUGIN_DIR "${LIMBWAVE_PLUGIN_BUILD_DIR}")
set(LIMBWAVE_CONFIG_ASSETS_DIR "${PROJECT_SOURCE_DIR}/assets")
configure_package_config_file(cmake/limbwaveConfig.cmake.in ${PROJECT_BINARY_DIR}/limbwaveConfig.cmake
                              INSTALL_DESTINATION ${PROJECT_BINARY_DIR} INSTALL_PREFIX ${PROJECT_BINARY_DIR})
install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/limbwave/assets)
