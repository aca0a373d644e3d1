# The whole pipeline in closed loop over several worlds: zero heap allocations per cycle after
# warm-up, and bit-identical runs. Its own executable: the allocation test replaces operator new.
offroad_add_test(pipeline_loop test_pipeline_alloc.cpp test_pipeline_determinism.cpp)
# The simulated closed loop comes from the examples' driver (examples/common).
target_include_directories(offroad_test_pipeline_loop PRIVATE "${PROJECT_SOURCE_DIR}/examples")
