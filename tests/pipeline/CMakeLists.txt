offroad_add_test(pipeline test_pipeline.cpp test_closed_loop.cpp test_open_loop_pipeline.cpp)
# test_open_loop_pipeline.cpp defines kNoPoints as test_pipeline.cpp does: compiled on its own, outside
# the unity file (OFFROAD_UNITY_BUILD), until one of the two is renamed.
set_source_files_properties(test_open_loop_pipeline.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# The closed-loop test drives the simulator through the examples' driver (examples/common).
target_include_directories(offroad_test_pipeline PRIVATE "${PROJECT_SOURCE_DIR}/examples")
