find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (data-folder lookup, seeds).
add_library(offroad_test_support INTERFACE)
target_include_directories(offroad_test_support INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_compile_definitions(offroad_test_support INTERFACE "OFFROAD_DATA_DIR_DEFAULT=\"${OFFROAD_DATA_DIR}\"")
target_link_libraries(offroad_test_support INTERFACE offroad::offroad offroad_warnings GTest::gtest GTest::gtest_main)

# One executable per component folder: offroad_add_test(<folder> <sources...>).
function(offroad_add_test folder)
  set(target "offroad_test_${folder}")
  add_executable(${target} ${ARGN})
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
add_subdirectory(hardware)
add_subdirectory(sim)
add_subdirectory(control)
add_subdirectory(pipeline)
add_subdirectory(pipeline_loop)
