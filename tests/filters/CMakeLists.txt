offroad_add_test(filters test_normalized_convolution.cpp test_gradient.cpp test_distance_transform.cpp
                 test_rise_edges.cpp)
