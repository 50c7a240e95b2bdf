add_executable(bench_dataset bench_dataset.cpp)
target_include_directories(bench_dataset PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(bench_dataset PRIVATE omnidp::dataset omnidp::sim omnidp::robot ${HDF5_C_LIBRARIES} benchmark::benchmark)

add_executable(bench_robot bench_robot.cpp)
target_link_libraries(bench_robot PRIVATE omnidp::robot)
target_compile_definitions(bench_robot PRIVATE OMNIDP_CYCLONE_PEER="$<TARGET_FILE:cyclone_peer>"
  OMNIDP_CYCLONE_CONFIG="${PROJECT_SOURCE_DIR}/robot/config/cyclonedds-loopback.xml")
add_dependencies(bench_robot cyclone_peer)

add_executable(bench_lidar bench_lidar.cpp)
target_link_libraries(bench_lidar PRIVATE omnidp::lidar omnidp::sim benchmark::benchmark)

add_executable(bench_teleop bench_teleop.cpp)
target_link_libraries(bench_teleop PRIVATE omnidp::teleop)
# Both arms in one NLP (solve_both) against two ArmIk solves.
add_executable(bench_dual_arm_ik bench_dual_arm_ik.cpp)
target_link_libraries(bench_dual_arm_ik PRIVATE omnidp::teleop)

add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE omnidp::sim)

add_executable(bench_session bench_session.cpp)
target_link_libraries(bench_session PRIVATE omnidp::session omnidp::sim)

add_executable(bench_policy bench_policy.cpp)
target_link_libraries(bench_policy PRIVATE omnidp::inference)

add_executable(bench_view bench_view.cpp)
target_link_libraries(bench_view PRIVATE omnidp::view omnidp::sim nlohmann_json::nlohmann_json benchmark::benchmark)

add_executable(bench_browse bench_browse.cpp)
target_link_libraries(bench_browse PRIVATE omnidp::browse omnidp::sim omnidp::robot benchmark::benchmark)

add_executable(bench_robot_model bench_robot_model.cpp)
target_link_libraries(bench_robot_model PRIVATE omnidp::robot benchmark::benchmark)
