# view: the operator's view in the headset (LiDAR cloud, robot markers, HUD) as messages, and
# the thread that publishes them from a teleop session to the WebXR server.
add_library(omnidp_view src/view_messages.cpp src/operator_view.cpp)
add_library(omnidp::view ALIAS omnidp_view)
target_include_directories(omnidp_view PUBLIC include)
target_link_libraries(omnidp_view PUBLIC omnidp::session omnidp::xr omnidp::lidar omnidp::robot Eigen3::Eigen
                      PRIVATE omnidp::core nlohmann_json::nlohmann_json Threads::Threads)
