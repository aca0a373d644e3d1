offroad_add_test(io test_kitti_reader.cpp)
