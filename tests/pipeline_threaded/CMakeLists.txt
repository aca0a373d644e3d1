# The threaded pipeline: its own executable, the one .ci/run also builds and runs under
# ThreadSanitizer. It replaces the global operator new (allocation counting, one TU).
offroad_add_test(pipeline_threaded test_threaded_pipeline.cpp test_threaded_closed_loop.cpp)
# The closed-loop test drives the simulator through the examples' driver (examples/common).
target_include_directories(offroad_test_pipeline_threaded PRIVATE "${PROJECT_SOURCE_DIR}/examples")
