offroad_add_test(sim test_terrain_world.cpp)
