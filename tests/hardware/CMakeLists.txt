offroad_add_test(hardware test_warthog_vlp32c.cpp test_warthog_vlp32c_params_file.cpp)
# The params-file test reads the documented example file from the source tree.
target_compile_definitions(offroad_test_hardware PRIVATE "OFFROAD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
