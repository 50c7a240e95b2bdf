include(GoogleTest)
add_executable(test_xr test_xr_message.cpp test_websocket.cpp test_http_request.cpp)
target_link_libraries(test_xr PRIVATE omnidp::xr omnidp::core GTest::gtest_main)
gtest_discover_tests(test_xr DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
