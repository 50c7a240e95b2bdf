# robot: the G1 on DDS (unitree_hg types, CRC, RobotLink). Fast DDS stays inside this folder.

# Types generated from our IDL at build time; never edited by hand.
set(OMNIDP_IDL_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_hg.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/sensor_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/omnidp_msgs.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/idl/unitree_api.idl)
set(OMNIDP_IDL_GEN ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(gen_sources "")
set(gen_outputs "")
foreach(idl unitree_hg sensor_msgs omnidp_msgs unitree_api)
  list(APPEND gen_sources ${OMNIDP_IDL_GEN}/${idl}.cxx ${OMNIDP_IDL_GEN}/${idl}PubSubTypes.cxx)
  list(APPEND gen_outputs ${OMNIDP_IDL_GEN}/${idl}.cxx ${OMNIDP_IDL_GEN}/${idl}PubSubTypes.cxx
                          ${OMNIDP_IDL_GEN}/${idl}.h ${OMNIDP_IDL_GEN}/${idl}PubSubTypes.h)
endforeach()
add_custom_command(
  OUTPUT ${gen_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${OMNIDP_IDL_GEN}
  COMMAND ${FASTDDSGEN} -replace -d ${OMNIDP_IDL_GEN} ${OMNIDP_IDL_FILES} > /dev/null
  DEPENDS ${OMNIDP_IDL_FILES}
  COMMENT "fastddsgen: generating unitree_hg, unitree_api, sensor_msgs and omnidp DDS types")
add_library(omnidp_robot_msgs STATIC ${gen_sources})
target_include_directories(omnidp_robot_msgs PUBLIC ${OMNIDP_IDL_GEN})
target_link_libraries(omnidp_robot_msgs PUBLIC fastrtps fastcdr)
target_compile_options(omnidp_robot_msgs PRIVATE -w)

# The G1 URDF compiled into the library (robot/urdf/g1_29dof_dex3.urdf stays the source).
set(g1_urdf ${CMAKE_CURRENT_SOURCE_DIR}/urdf/g1_29dof_dex3.urdf)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${g1_urdf})
file(READ ${g1_urdf} OMNIDP_G1_URDF)
configure_file(urdf/embed.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/g1_urdf_embed.cpp @ONLY)

add_library(omnidp_robot
  ${CMAKE_CURRENT_BINARY_DIR}/g1_urdf_embed.cpp
  src/arm_kinematics.cpp
  src/command_filter.cpp
  src/crc.cpp
  src/dds_convert.cpp
  src/dds_wire.cpp
  src/link_check.cpp
  src/loco_api.cpp
  src/loco_client.cpp
  src/net_interfaces.cpp
  src/robot_link.cpp
  src/robot_model.cpp
  src/robot_state.cpp
  src/tick_clock.cpp)
add_library(omnidp::robot ALIAS omnidp_robot)
target_include_directories(omnidp_robot PUBLIC include)
target_link_libraries(omnidp_robot PUBLIC Eigen3::Eigen omnidp::core PRIVATE omnidp_robot_msgs urdfdom::urdfdom_model nlohmann_json::nlohmann_json)
