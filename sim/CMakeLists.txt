# sim: stand-ins for the robot and the LiDAR: the synthetic episode source and the MuJoCo world.
find_package(Threads REQUIRED)
# The default scene compiled in as a string literal.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scenes/table.xml OMNIDP_TABLE_SCENE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scenes/table.xml)
# configure_file rewrites the file only when the scene changed (no rebuild on every configure).
configure_file(scenes/table_scene.inc.in ${CMAKE_CURRENT_BINARY_DIR}/generated/table_scene.inc @ONLY)

add_library(omnidp_sim src/synthetic_episode.cpp src/mujoco_world.cpp src/sim_runner.cpp src/loco_service.cpp
  src/embedded_sim.cpp)
add_library(omnidp::sim ALIAS omnidp_sim)
target_include_directories(omnidp_sim PUBLIC include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated ${MUJOCO_INCLUDE_DIR})
target_link_libraries(omnidp_sim PUBLIC omnidp::dataset omnidp::robot PRIVATE omnidp::lidar ${MUJOCO_LIBRARY} Threads::Threads)
add_subdirectory(tasks)
