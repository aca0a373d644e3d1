offroad_add_test(presets test_warthog_vlp32c.cpp test_warthog_vlp32c_params_file.cpp)
# The params-file test reads the documented example file from the source tree.
target_compile_definitions(offroad_test_presets PRIVATE "OFFROAD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
