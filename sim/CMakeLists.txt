# sim: stand-ins for the robot and the LiDAR. For now the synthetic episode source; the MuJoCo
# simulator joins it.
add_library(omnidp_sim src/synthetic_episode.cpp)
add_library(omnidp::sim ALIAS omnidp_sim)
target_include_directories(omnidp_sim PUBLIC include)
target_link_libraries(omnidp_sim PUBLIC omnidp::dataset PRIVATE omnidp::lidar)
