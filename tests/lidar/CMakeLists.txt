include(GoogleTest)
add_executable(test_lidar test_frame_assembler.cpp test_livox_packet.cpp test_livox_udp_source.cpp
                          test_pointcloud2.cpp test_prepare_frame.cpp)
target_link_libraries(test_lidar PRIVATE omnidp::lidar GTest::gtest_main)
gtest_discover_tests(test_lidar DISCOVERY_TIMEOUT 60)
