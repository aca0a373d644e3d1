find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (data-folder lookup, seeds).
add_library(offroad_test_support INTERFACE)
target_include_directories(offroad_test_support INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_compile_definitions(offroad_test_support INTERFACE "OFFROAD_DATA_DIR_DEFAULT=\"${OFFROAD_DATA_DIR}\"")
target_link_libraries(offroad_test_support INTERFACE offroad::offroad offroad_warnings GTest::gtest GTest::gtest_main)

# Test executables whose run, not their compile, dominates an unoptimised build (measured under
# clang ASan+UBSan, user CPU seconds: offroad_test_planning runs 90 s at -O0, 8 s at -O1, and
# compiles in 20 s at -O0, 65 s at -O1; offroad_test_sim runs 187 s / 16 s, compiles 21 s / 43 s;
# offroad_test_evaluation and offroad_test_grid run 76 s and 54 s at -O0 and compile 21 -> 51 s
# and 7 -> 18 s; offroad_test_pipeline_loop, io, control and estimation cost as much or more in
# all at -O1). CI's ASan build passes -DOFFROAD_SLOW_TEST_OPTIONS=-O1; empty by default.
set(OFFROAD_SLOW_TEST_OPTIONS "" CACHE STRING "Extra compile options of the run-heavy test executables")
set(OFFROAD_SLOW_TESTS planning sim evaluation grid)

# Test executables left out of OFFROAD_UNITY_BUILD: their sources share little, and g++ -O3 takes
# longer over the one big file than over the separate ones (offroad_test_control: 224 s of CPU
# unity, 192 s apart; offroad_test_planning: 39 s unity, 61 s apart).
set(OFFROAD_NO_UNITY_TESTS control)

# One executable per component folder: offroad_add_test(<folder> <sources...>).
# With OFFROAD_UNITY_BUILD all sources of one executable, including those added later with
# target_sources(), are compiled as one translation unit, so file-scope names (anonymous-namespace
# helpers, static functions, using-declarations, macros) must differ between the files of one
# executable. A file that cannot follow that is left out of the unity file:
#   set_source_files_properties(test_x.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
function(offroad_add_test folder)
  set(target "offroad_test_${folder}")
  add_executable(${target} ${ARGN})
  if(OFFROAD_UNITY_BUILD AND NOT folder IN_LIST OFFROAD_NO_UNITY_TESTS)
    # Batch size 0: one unity file per executable whatever its number of sources; the 20-odd
    # executables still keep both cores busy.
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
  if(folder IN_LIST OFFROAD_SLOW_TESTS)
    target_compile_options(${target} PRIVATE ${OFFROAD_SLOW_TEST_OPTIONS})
  endif()
  target_link_libraries(${target} PRIVATE offroad_test_support)
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/tests")
  gtest_discover_tests(${target} TEST_PREFIX "${folder}." DISCOVERY_TIMEOUT 60
    PROPERTIES ENVIRONMENT "OFFROAD_DATA_DIR=${OFFROAD_DATA_DIR}")
endfunction()

add_subdirectory(core)
add_subdirectory(io)
add_subdirectory(planning)
add_subdirectory(grid)
add_subdirectory(mapping)
add_subdirectory(mapping_alloc)
add_subdirectory(filters)
add_subdirectory(costmap)
add_subdirectory(estimation)
add_subdirectory(presets)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(pipeline)
add_subdirectory(bad_input)
add_subdirectory(pipeline_threaded)
add_subdirectory(pipeline_loop)
add_subdirectory(evaluation)
if(OFFROAD_BUILD_PYTHON)
  add_subdirectory(python)
endif()
