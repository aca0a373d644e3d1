cmake_minimum_required(VERSION 3.16)

project(offroad
  VERSION 0.1.0
  DESCRIPTION "Header-only C++17 local mapping and planning for ground robots in unknown off-road terrain"
  LANGUAGES CXX)

# PROJECT_IS_TOP_LEVEL exists from CMake 3.21; compute it ourselves for older versions.
if(CMAKE_VERSION VERSION_LESS 3.21)
  if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
    set(PROJECT_IS_TOP_LEVEL ON)
  else()
    set(PROJECT_IS_TOP_LEVEL OFF)
  endif()
endif()

option(OFFROAD_BUILD_TESTS "Build the offroad unit tests" ${PROJECT_IS_TOP_LEVEL})
option(OFFROAD_BUILD_EXAMPLES "Build the offroad examples and command-line tools" ${PROJECT_IS_TOP_LEVEL})
# CI's sanitizer build: OFF leaves the example programs that no test of the configuration runs
# (offroad_hello, offroad_compose_your_own; offroad_soak outside optimised builds) out of `all`.
option(OFFROAD_BUILD_UNTESTED_EXAMPLES "Build the examples that no test runs in this configuration" ON)
option(OFFROAD_BUILD_BENCHMARKS "Build offroad_benchmarks (needs Google Benchmark)" ${PROJECT_IS_TOP_LEVEL})
option(OFFROAD_INSTALL "Generate offroad's install rules" ${PROJECT_IS_TOP_LEVEL})
option(OFFROAD_WARNINGS_AS_ERRORS "Treat compiler warnings as errors in offroad's own targets" OFF)
option(OFFROAD_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
# The Python module (python/, pybind11 + numpy): off by default, so a C++ consumer never needs
# Python; scripts/test and CI turn it on.
option(OFFROAD_BUILD_PYTHON "Build the Python extension module offroad (needs pybind11 and numpy)" OFF)
# CI's time: one translation unit per test executable (gtest, Eigen and the library headers parsed,
# and their templates instantiated and optimised, once per executable rather than once per file).
# OFF by default: an edit to one test file then rebuilds only that file.
option(OFFROAD_UNITY_BUILD "Unity-build offroad's test executables (faster full builds, as in CI)" OFF)

include(GNUInstallDirs)

# Eigen: 3.4 installs Eigen3Config with a version file that refuses 5.x requests and vice versa,
# so ask for any version and check the floor ourselves.
find_package(Eigen3 REQUIRED NO_MODULE)
if(DEFINED Eigen3_VERSION AND Eigen3_VERSION VERSION_LESS 3.4)
  message(FATAL_ERROR "offroad needs Eigen 3.4 or newer, found ${Eigen3_VERSION}")
endif()

# ---- the library --------------------------------------------------------------------------
set(OFFROAD_GENERATED_INCLUDE_DIR "${PROJECT_BINARY_DIR}/generated/include")
configure_file(cmake/version.hpp.in "${OFFROAD_GENERATED_INCLUDE_DIR}/offroad/version.hpp" @ONLY)

add_library(offroad INTERFACE)
add_library(offroad::offroad ALIAS offroad)
target_compile_features(offroad INTERFACE cxx_std_17)
# std::thread (ThreadedPipeline): Threads::Threads adds -pthread where the C library needs it.
find_package(Threads REQUIRED)
target_link_libraries(offroad INTERFACE Eigen3::Eigen Threads::Threads)
target_include_directories(offroad INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${OFFROAD_GENERATED_INCLUDE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# ---- settings for offroad's own binaries (never applied to a consumer) ----------------------
if(PROJECT_IS_TOP_LEVEL)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
  set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
endif()

# Internal target carrying the warning flags; linked only by tests, examples and benchmarks.
add_library(offroad_warnings INTERFACE)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(offroad_warnings INTERFACE
    -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion)
  if(OFFROAD_WARNINGS_AS_ERRORS)
    target_compile_options(offroad_warnings INTERFACE -Werror)
  endif()
endif()

# Real third-party data beside the checkout (never copied into the project).
set(_offroad_default_data "")
if(EXISTS "${PROJECT_SOURCE_DIR}/../shared/data")
  get_filename_component(_offroad_default_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
endif()
set(OFFROAD_DATA_DIR "${_offroad_default_data}" CACHE PATH
  "Folder with the shared real data (movingai/, lidar/, terrain/); tests that need it skip when empty")

if(OFFROAD_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(OFFROAD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(OFFROAD_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(OFFROAD_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(OFFROAD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "OFFROAD_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_subdirectory(tests/fuzz)
endif()

# ---- install and package -------------------------------------------------------------------
if(OFFROAD_INSTALL)
  include(CMakePackageConfigHelpers)
  set(OFFROAD_CMAKE_DIR "${CMAKE_INSTALL_DATADIR}/cmake/offroad")
  install(TARGETS offroad EXPORT offroadTargets)
  install(DIRECTORY include/offroad DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")
  install(FILES "${OFFROAD_GENERATED_INCLUDE_DIR}/offroad/version.hpp"
    DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/offroad")
  install(EXPORT offroadTargets NAMESPACE offroad:: DESTINATION "${OFFROAD_CMAKE_DIR}")
  configure_package_config_file(cmake/offroadConfig.cmake.in
    "${PROJECT_BINARY_DIR}/offroadConfig.cmake" INSTALL_DESTINATION "${OFFROAD_CMAKE_DIR}")
  if(CMAKE_VERSION VERSION_LESS 3.14)
    write_basic_package_version_file("${PROJECT_BINARY_DIR}/offroadConfigVersion.cmake"
      COMPATIBILITY SameMajorVersion)
  else()
    write_basic_package_version_file("${PROJECT_BINARY_DIR}/offroadConfigVersion.cmake"
      COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
  endif()
  install(FILES "${PROJECT_BINARY_DIR}/offroadConfig.cmake" "${PROJECT_BINARY_DIR}/offroadConfigVersion.cmake"
    DESTINATION "${OFFROAD_CMAKE_DIR}")
  install(FILES LICENSE README.md DESTINATION "${CMAKE_INSTALL_DATADIR}/doc/offroad")
endif()
