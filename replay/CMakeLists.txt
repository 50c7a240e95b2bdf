# replay: a recorded episode back onto the robot or the simulator, with the safety filter.
add_library(omnidp_replay src/replay.cpp)
add_library(omnidp::replay ALIAS omnidp_replay)
target_include_directories(omnidp_replay PUBLIC include)
target_link_libraries(omnidp_replay PUBLIC omnidp::robot PRIVATE omnidp::dataset)
