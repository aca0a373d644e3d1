# offroad_test_planning: one source per planner; later planners append theirs to this list.
set(OFFROAD_PLANNING_TESTS
  test_astar_movingai.cpp
  test_astar_reference.cpp
  test_astar_edge_cases.cpp
  test_arc_segment_sampler.cpp
  test_pure_pursuit.cpp)
offroad_add_test(planning ${OFFROAD_PLANNING_TESTS})
