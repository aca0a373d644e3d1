find_package(benchmark REQUIRED)

# offroad_benchmarks: one source file per component.
add_executable(offroad_benchmarks
  bench_core.cpp
  bench_ilqr.cpp)
target_link_libraries(offroad_benchmarks PRIVATE offroad::offroad offroad_warnings benchmark::benchmark_main)
target_compile_definitions(offroad_benchmarks PRIVATE "OFFROAD_DATA_DIR_DEFAULT=\"${OFFROAD_DATA_DIR}\"")
