# Its own executable: it replaces the global operator new to count allocations.
offroad_add_test(mapping_alloc test_terrain_mapper_alloc.cpp)
