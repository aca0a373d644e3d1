offroad_add_test(io test_kitti_reader.cpp test_pcd_reader.cpp test_npy_writer.cpp test_esri_ascii_reader.cpp
  test_params_reader.cpp test_scan_sequence.cpp test_pose_file_reader.cpp test_label_reader.cpp)
