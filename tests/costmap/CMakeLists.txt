offroad_add_test(costmap test_default_cost.cpp test_inflation.cpp test_cost_map.cpp test_ros_export.cpp)
