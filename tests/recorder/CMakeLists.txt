include(GoogleTest)
add_executable(test_recorder test_recorder.cpp)
target_link_libraries(test_recorder PRIVATE omnidp::recorder omnidp::sim GTest::gtest_main)
gtest_discover_tests(test_recorder DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
