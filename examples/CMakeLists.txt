# Examples and command-line tools; binaries land in build/bin/.
add_executable(offroad_hello hello.cpp)
target_link_libraries(offroad_hello PRIVATE offroad::offroad offroad_warnings)
