# The threaded pipeline: its own executable, the one .ci/run also builds and runs under
# ThreadSanitizer.
offroad_add_test(pipeline_threaded test_threaded_pipeline.cpp test_threaded_closed_loop.cpp)
# The closed-loop test drives the simulator through the examples' driver (examples/common).
target_include_directories(offroad_test_pipeline_threaded PRIVATE "${PROJECT_SOURCE_DIR}/examples")
# Zero allocation per cycle on both threads: replaces the global operator new, so its own executable.
offroad_add_test(pipeline_threaded_alloc test_threaded_alloc.cpp)
