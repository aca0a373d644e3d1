offroad_add_test(core test_math.cpp test_grid_geometry.cpp test_errors.cpp test_pose2.cpp)
