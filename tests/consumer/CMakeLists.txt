# A downstream project consuming offroad in one of three ways (CI builds all three):
#   -DOFFROAD_CONSUME=find_package   (default; set CMAKE_PREFIX_PATH to the install prefix)
#   -DOFFROAD_CONSUME=subdirectory   -DOFFROAD_SOURCE_DIR=<offroad checkout>
#   -DOFFROAD_CONSUME=fetchcontent   -DOFFROAD_SOURCE_DIR=<offroad checkout>
cmake_minimum_required(VERSION 3.16)
project(offroad_consumer LANGUAGES CXX)

set(OFFROAD_CONSUME "find_package" CACHE STRING "How to bring in offroad")

if(OFFROAD_CONSUME STREQUAL "find_package")
  find_package(offroad 0.1 CONFIG REQUIRED)
elseif(OFFROAD_CONSUME STREQUAL "subdirectory")
  add_subdirectory("${OFFROAD_SOURCE_DIR}" offroad-build)
elseif(OFFROAD_CONSUME STREQUAL "fetchcontent")
  include(FetchContent)
  FetchContent_Declare(offroad SOURCE_DIR "${OFFROAD_SOURCE_DIR}")
  FetchContent_MakeAvailable(offroad)
else()
  message(FATAL_ERROR "OFFROAD_CONSUME must be find_package, subdirectory or fetchcontent")
endif()

# As a subproject offroad must not build its tests, examples or benchmarks.
if(TARGET offroad_benchmarks OR TARGET offroad_test_core)
  message(FATAL_ERROR "offroad built its own targets inside a consumer project")
endif()

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE offroad::offroad)
# The consumer's own strict flags must be satisfied by offroad's headers.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)
endif()
