add_executable(test_core test_pacer.cpp test_clock.cpp)
target_link_libraries(test_core PRIVATE omnidp::core GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60)
