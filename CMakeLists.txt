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

# ---- install + exported package ----
install(EXPORT limbwaveTargets NAMESPACE limbwave:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/limbwave)
configure_package_config_file(cmake/limbwaveConfig.cmake.in ${PROJECT_BINARY_DIR}/limbwaveConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/limbwave)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/limbwaveConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/limbwaveConfig.cmake ${PROJECT_BINARY_DIR}/limbwaveConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/limbwave)
install(DIRECTORY assets/ DESTINATION ${CMAKE_INSTALL_DATADIR}/limbwave/assets)
