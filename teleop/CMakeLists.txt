# teleop: XR mapping, arm IK (Ipopt inside), hand and locomotion maps, the control step.
# Pure code, no I/O.
add_library(omnidp_teleop src/arm_ik.cpp src/mapping.cpp src/teleop_controller.cpp)
add_library(omnidp::teleop ALIAS omnidp_teleop)
target_include_directories(omnidp_teleop PUBLIC include)
target_link_libraries(omnidp_teleop PUBLIC omnidp::robot omnidp::dataset omnidp::xr PRIVATE PkgConfig::IPOPT)
