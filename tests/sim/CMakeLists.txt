include(GoogleTest)
add_executable(test_sim test_mujoco_world.cpp test_sim_runner.cpp test_loco_service.cpp test_tasks.cpp test_grasp.cpp test_gravity.cpp)
target_link_libraries(test_sim PRIVATE omnidp::sim omnidp::sim_tasks omnidp::teleop omnidp::lidar omnidp::robot GTest::gtest_main)
gtest_discover_tests(test_sim DISCOVERY_TIMEOUT 60)
