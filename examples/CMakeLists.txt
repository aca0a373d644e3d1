# Examples and command-line tools; binaries land in build/bin/.
add_executable(offroad_hello hello.cpp)
target_link_libraries(offroad_hello PRIVATE offroad::offroad offroad_warnings)

# Figures shared by the tools, drawn and written as PNG with Cairo (a dependency of the tools only,
# never of the library; figure.hpp keeps cairo.h to itself).
find_package(PkgConfig)
if(NOT PkgConfig_FOUND)
  message(FATAL_ERROR "offroad's tools find Cairo with pkg-config (Debian: apt install pkg-config libcairo2-dev); "
                      "configure with -DOFFROAD_BUILD_EXAMPLES=OFF to build without them")
endif()
pkg_check_modules(CAIRO IMPORTED_TARGET cairo)
if(NOT CAIRO_FOUND)
  message(FATAL_ERROR "offroad's tools need Cairo (Debian: apt install libcairo2-dev fonts-dejavu-core); "
                      "configure with -DOFFROAD_BUILD_EXAMPLES=OFF to build without them")
endif()
add_library(offroad_examples_common STATIC common/figure.cpp)
target_include_directories(offroad_examples_common PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(offroad_examples_common PUBLIC offroad::offroad PRIVATE PkgConfig::CAIRO offroad_warnings)

if(OFFROAD_BUILD_TESTS)
  # offroad_add_test() comes from tests/CMakeLists.txt, which the top level reads first;
  # gtest_discover_tests() needs GoogleTest's module variables in this directory too.
  include(GoogleTest)
  offroad_add_test(examples_common common/test_figure.cpp)
  target_link_libraries(offroad_test_examples_common PRIVATE offroad_examples_common)
  # The ROS 2 node's logic (examples/ros2, docs/ros2.md) driven with message-shaped structs.
  target_sources(offroad_test_examples_common PRIVATE tests/test_ros2_node.cpp)
endif()

# offroad_scan2map: one scan file in, map layers out (.npy + PNG previews).
add_executable(offroad_scan2map scan2map.cpp)
target_link_libraries(offroad_scan2map PRIVATE offroad_examples_common offroad_warnings)

if(OFFROAD_BUILD_TESTS)
  # The command-line tools as a user runs them.
  offroad_add_test(tools tests/test_scan2map.cpp)
  target_compile_definitions(offroad_test_tools PRIVATE "OFFROAD_SCAN2MAP_EXE=\"$<TARGET_FILE:offroad_scan2map>\"")
  add_dependencies(offroad_test_tools offroad_scan2map)
endif()

# offroad_demo: the whole pipeline in closed loop on a simulated Warthog (figure + summary line).
add_executable(offroad_demo demo.cpp)
target_link_libraries(offroad_demo PRIVATE offroad_examples_common offroad_warnings)

if(OFFROAD_BUILD_TESTS)
  # offroad_demo --params FILE: the parameter-file failures through the tool.
  target_sources(offroad_test_tools PRIVATE tests/test_demo_params.cpp)
  target_compile_definitions(offroad_test_tools PRIVATE "OFFROAD_DEMO_EXE=\"$<TARGET_FILE:offroad_demo>\""
                                                        "OFFROAD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
  add_dependencies(offroad_test_tools offroad_demo)
endif()

# offroad_compose_your_own: the same components composed for another robot and lidar.
add_executable(offroad_compose_your_own compose_your_own.cpp)
target_link_libraries(offroad_compose_your_own PRIVATE offroad_examples_common offroad_warnings)

# offroad_soak: one pipeline driving world after world for simulated minutes or hours; checks
# memory, NaN, collisions, allocations and cycle time (docs/robustness.md, "Soak"). It counts heap
# allocations with the tests' replacement of operator new (tests/support, header only).
add_executable(offroad_soak soak.cpp)
target_include_directories(offroad_soak PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
target_link_libraries(offroad_soak PRIVATE offroad_examples_common offroad_warnings)

if(OFFROAD_BUILD_TESTS AND CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
  # One simulated minute, run twice (two processes: same digest). Optimised builds only: a Debug /
  # sanitizer build needs many minutes for it (CI runs the 10-minute soak on the g++ Release build).
  add_test(NAME tools.soak_twice_1min
           COMMAND "${CMAKE_COMMAND}" "-DSOAK=$<TARGET_FILE:offroad_soak>" -DMINUTES=1
                   -P "${CMAKE_CURRENT_SOURCE_DIR}/tests/soak_twice.cmake")
endif()

# offroad_replay: a recorded lidar drive (scans + poses) through the Warthog preset, open loop,
# scored against what really happened (docs/real_data.md). Every part includes the preset's
# parameters, and with them the pipeline's headers: a unity build (as CI's) compiles them once.
add_executable(offroad_replay replay/replay_main.cpp replay/replay_input.cpp replay/replay_run.cpp
                              replay/replay_figures.cpp)
if(OFFROAD_UNITY_BUILD)
  set_target_properties(offroad_replay PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
endif()
target_link_libraries(offroad_replay PRIVATE offroad_examples_common offroad_warnings)
# Its tests replay a real 16-scan sequence twice: like the run-heavy test executables, the tool
# takes OFFROAD_SLOW_TEST_OPTIONS (tests/CMakeLists.txt; -O1 in CI's sanitizer build).
if(OFFROAD_BUILD_TESTS AND OFFROAD_SLOW_TEST_OPTIONS)
  target_compile_options(offroad_replay PRIVATE ${OFFROAD_SLOW_TEST_OPTIONS})
endif()

if(OFFROAD_BUILD_TESTS)
  target_sources(offroad_test_tools PRIVATE tests/test_replay.cpp)
  target_compile_definitions(offroad_test_tools PRIVATE "OFFROAD_REPLAY_EXE=\"$<TARGET_FILE:offroad_replay>\"")
  add_dependencies(offroad_test_tools offroad_replay)
endif()

# OFFROAD_BUILD_UNTESTED_EXAMPLES=OFF (CI's ASan build): what no test here runs leaves `all`, about
# 190 s of clang -O0 + ASan compile (measured: soak 92 s, compose_your_own 82 s, hello 13 s);
# the g++ build of CI still compiles them with warnings as errors, and `--target` builds them.
if(NOT OFFROAD_BUILD_UNTESTED_EXAMPLES)
  set_target_properties(offroad_hello offroad_compose_your_own PROPERTIES EXCLUDE_FROM_ALL ON)
  if(NOT CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
    set_target_properties(offroad_soak PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endif()

