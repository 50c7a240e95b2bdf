# sim: stand-ins for the robot and the LiDAR: the synthetic episode source and the MuJoCo world.
find_package(Threads REQUIRED)
# The default scene compiled in as a string literal.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scenes/table.xml OMNIDP_TABLE_SCENE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/table.xml)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/table_scene.inc "R\"omnidp_scene(${OMNIDP_TABLE_SCENE})omnidp_scene\"")

add_library(omnidp_sim src/synthetic_episode.cpp src/mujoco_world.cpp src/sim_runner.cpp)
add_library(omnidp::sim ALIAS omnidp_sim)
target_include_directories(omnidp_sim PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${MUJOCO_INCLUDE_DIR})
target_link_libraries(omnidp_sim PUBLIC omnidp::dataset omnidp::robot PRIVATE omnidp::lidar ${MUJOCO_LIBRARY})
