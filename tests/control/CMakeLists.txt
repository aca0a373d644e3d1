offroad_add_test(control test_ilqr.cpp test_diff_drive.cpp test_diff_drive_tracker.cpp)
