# Issue 10's bad-input rows that no component test covered (docs/robustness.md). Its own
# executable: test_pipeline_bad_input.cpp replaces the global operator new to count allocations.
offroad_add_test(bad_input test_bad_input.cpp test_pipeline_bad_input.cpp)
