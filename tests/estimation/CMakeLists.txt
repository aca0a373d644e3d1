offroad_add_test(estimation test_ekf.cpp test_planar_fusion.cpp test_consistency.cpp test_local_enu.cpp
                 test_odometry_frame.cpp)
