include(GoogleTest)
add_executable(test_recorder test_recorder.cpp test_unitree_examples.cpp)
target_link_libraries(test_recorder PRIVATE omnidp::recorder omnidp::sim omnidp::validation GTest::gtest_main nlohmann_json::nlohmann_json)
# Unitree's SDK examples played by the CycloneDDS peer (tests/robot).
target_include_directories(test_recorder PRIVATE ${PROJECT_SOURCE_DIR}/tests/robot)
target_compile_definitions(test_recorder PRIVATE
  OMNIDP_CYCLONE_PEER="$<TARGET_FILE:cyclone_peer>"
  OMNIDP_CYCLONE_CONFIG="${PROJECT_SOURCE_DIR}/robot/config/cyclonedds-loopback.xml")
add_dependencies(test_recorder cyclone_peer)
gtest_discover_tests(test_recorder DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The recorder as a sink, fed directly: no DDS, no sockets.
add_executable(test_recorder_sink test_recorder_sink.cpp)
target_link_libraries(test_recorder_sink PRIVATE omnidp::recorder omnidp::dataset omnidp::robot GTest::gtest_main nlohmann_json::nlohmann_json)
gtest_discover_tests(test_recorder_sink DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
