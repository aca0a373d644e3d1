offroad_add_test(pipeline test_pipeline.cpp test_closed_loop.cpp test_open_loop_pipeline.cpp)
# The closed-loop test drives the simulator through the examples' driver (examples/common).
target_include_directories(offroad_test_pipeline PRIVATE "${PROJECT_SOURCE_DIR}/examples")
