# libFuzzer targets (clang only; enabled by -DOFFROAD_BUILD_FUZZERS=ON, see docs/robustness.md).
# Adding a target is one line: offroad_add_fuzzer(<name> fuzz_<name>.cpp), plus a seed corpus in
# corpus/<name>/ and optionally a dictionary <name>.dict; tests/fuzz/run_fuzzers.sh finds all three.

set(OFFROAD_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# fuzz_<name> from <source>, with the fuzzer and sanitizers, and with offroad's assertions on
# whatever the build type (a fuzzer must see OFFROAD_ASSERT / eigen_assert fire). Further
# arguments are extra compile options of that target.
function(offroad_add_fuzzer name source)
  set(target "fuzz_${name}")
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE offroad::offroad offroad_warnings)
  target_compile_options(${target} PRIVATE ${OFFROAD_FUZZ_FLAGS} -UNDEBUG ${ARGN})
  target_link_options(${target} PRIVATE ${OFFROAD_FUZZ_FLAGS})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/fuzz")
endfunction()

offroad_add_fuzzer(kitti_reader fuzz_kitti_reader.cpp)
offroad_add_fuzzer(pcd_reader fuzz_pcd_reader.cpp)
offroad_add_fuzzer(npy_reader fuzz_npy_reader.cpp)
offroad_add_fuzzer(esri_ascii_reader fuzz_esri_ascii_reader.cpp)
offroad_add_fuzzer(params_reader fuzz_params_reader.cpp)
offroad_add_fuzzer(movingai fuzz_movingai.cpp)
offroad_add_fuzzer(astar_grid fuzz_astar_grid.cpp)
offroad_add_fuzzer(point_cloud2_view fuzz_point_cloud2_view.cpp)
# Floating-point-heavy targets: comparison tracing turns every double compare inside Eigen into
# coverage features (11 k of them for the fusion), and libFuzzer then spends half its time
# rescheduling them. Their inputs are structured already (fuzz_input.hpp), so edge coverage suffices.
offroad_add_fuzzer(planar_fusion fuzz_planar_fusion.cpp -fno-sanitize-coverage=trace-cmp)
offroad_add_fuzzer(arc_segment_sampler fuzz_arc_segment_sampler.cpp)
offroad_add_fuzzer(terrain_mapper fuzz_terrain_mapper.cpp -fno-sanitize-coverage=trace-cmp)
