include(GoogleTest)
add_executable(test_view test_view_messages.cpp test_operator_view.cpp)
target_link_libraries(test_view PRIVATE omnidp::view omnidp::sim nlohmann_json::nlohmann_json GTest::gtest_main)
gtest_discover_tests(test_view DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
