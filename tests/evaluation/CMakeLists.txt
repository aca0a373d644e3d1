# test_height_error.cpp includes the allocation counter (it replaces the global operator new).
offroad_add_test(evaluation test_height_error.cpp test_driven_cells.cpp test_label_scoring.cpp
  test_label_scoring_rellis.cpp)
