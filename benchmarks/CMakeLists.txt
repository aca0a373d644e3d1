find_package(benchmark REQUIRED)

# offroad_benchmarks: one source file per component.
add_executable(offroad_benchmarks
  bench_core.cpp
  bench_io.cpp
  bench_sampler.cpp
  bench_mapping.cpp
  bench_astar.cpp
  bench_filters.cpp
  bench_costmap.cpp
  bench_ekf.cpp
  bench_sim.cpp
  bench_ilqr.cpp
  bench_pipeline.cpp
  bench_pipeline_threaded.cpp
  bench_replay.cpp)
target_link_libraries(offroad_benchmarks PRIVATE offroad::offroad offroad_warnings benchmark::benchmark_main)
target_compile_definitions(offroad_benchmarks PRIVATE "OFFROAD_DATA_DIR_DEFAULT=\"${OFFROAD_DATA_DIR}\"")
# OFFROAD_UNITY_BUILD (CI): the whole-pipeline benchmarks share one translation unit, so g++ -O3
# instantiates and optimises the pipeline once (89 s of CPU instead of 95 + 88 s for the first two);
# the others stay apart.
if(OFFROAD_UNITY_BUILD AND NOT CMAKE_VERSION VERSION_LESS 3.18)
  set_source_files_properties(bench_pipeline.cpp bench_pipeline_threaded.cpp bench_replay.cpp PROPERTIES UNITY_GROUP pipeline)
  set_target_properties(offroad_benchmarks PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
endif()

# Boost.Graph is the peer of AStarGrid in bench_astar.cpp: a benchmark-only, header-only dependency
# (Debian libboost-graph-dev), never one of the library. Without it the peer benchmark is left out.
find_package(Boost 1.65 QUIET)
if(Boost_FOUND)
  target_link_libraries(offroad_benchmarks PRIVATE Boost::headers)
  target_compile_definitions(offroad_benchmarks PRIVATE OFFROAD_HAVE_BOOST_GRAPH=1)
else()
  message(STATUS "offroad: Boost not found, AStar/boost_graph benchmark disabled")
endif()

# offroad_movingai MAP SCEN: the MovingAI runner for AStarGrid (lands in build/bin/).
add_executable(offroad_movingai offroad_movingai.cpp)
target_link_libraries(offroad_movingai PRIVATE offroad::offroad offroad_warnings)

if(OFFROAD_BUILD_TESTS)
  # offroad_movingai as a user runs it (malformed map / scenario files: exit status 2, one line).
  include(GoogleTest)
  offroad_add_test(tools_movingai tests/test_movingai_tool.cpp)
  target_compile_definitions(offroad_test_tools_movingai PRIVATE
    "OFFROAD_MOVINGAI_EXE=\"$<TARGET_FILE:offroad_movingai>\"")
  add_dependencies(offroad_test_tools_movingai offroad_movingai)
endif()
